"""graspnet-baseline's loss: objectness CE + view MSE + 0.2 x (score + angle CE + width + tolerance)."""

from __future__ import annotations

import torch
import torch.nn.functional as F

from tracking_zoo.conventions import MAX_GRASP_WIDTH

THRESH_BAD = 0.1  # a label below this is not a graspable target
MAX_TOLERANCE = 0.05  # m


def _huber(x: torch.Tensor, delta: float = 1.0) -> torch.Tensor:
    ax = x.abs()
    quad = ax.clamp(max=delta)
    return 0.5 * quad**2 + delta * (ax - quad)


def _masked_mean(x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    return (x * mask).sum() / (mask.sum() + 1e-6)


def graspnet_loss(out: dict) -> tuple[torch.Tensor, dict[str, float]]:
    """Total loss and its parts (floats) from end points with labels (see :mod:`tz_graspnet.labels`)."""
    obj_label = torch.gather(out["objectness_label"], 1, out["fp2_inds"])  # (B, Ns)
    obj_loss = F.cross_entropy(out["objectness_score"], obj_label)
    obj_mask = obj_label > 0

    view_err = F.mse_loss(out["view_score"], out["batch_grasp_view_label"], reduction="none")  # (B, Ns, V)
    view_loss = view_err[obj_mask].mean() if obj_mask.any() else view_err.sum() * 0.0

    label = out["batch_grasp_score"]  # (B, Ns, A, D)
    target_inds = label.argmax(dim=2, keepdim=True)  # best angle per depth (B, Ns, 1, D)
    target = torch.gather(label, 2, target_inds).squeeze(2)  # (B, Ns, D)
    target_w = torch.gather(out["batch_grasp_width_top"], 2, target_inds).squeeze(2)
    target_t = torch.gather(out["batch_grasp_tolerance_top"], 2, target_inds).squeeze(2)
    mask = (obj_mask[..., None] & (target > THRESH_BAD)).float()
    inds_ = target_inds.transpose(1, 2)  # (B, 1, Ns, D)
    pick = lambda name: torch.gather(out[name], 1, inds_).squeeze(1)  # noqa: E731
    score_loss = _masked_mean(_huber(pick("grasp_score_pred") - target), mask)
    angle_ce = F.cross_entropy(out["grasp_angle_cls_pred"], target_inds.squeeze(2), reduction="none")
    angle_loss = _masked_mean(angle_ce, mask)
    width_loss = _masked_mean(_huber((pick("grasp_width_pred") - target_w) / MAX_GRASP_WIDTH), mask)
    tol_loss = _masked_mean(_huber((pick("grasp_tolerance_pred") - target_t) / MAX_TOLERANCE), mask)
    grasp_loss = score_loss + angle_loss + width_loss + tol_loss
    total = obj_loss + view_loss + 0.2 * grasp_loss
    with torch.no_grad():
        obj_acc = (out["objectness_score"].argmax(1) == obj_label).float().mean()
    parts = {
        "loss": total.item(), "objectness": obj_loss.item(), "view": view_loss.item(), "score": score_loss.item(),
        "angle": angle_loss.item(), "width": width_loss.item(), "tolerance": tol_loss.item(),
        "objectness_acc": float(obj_acc),
    }
    return total, parts
