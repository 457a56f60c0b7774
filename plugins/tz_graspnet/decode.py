"""graspnet-baseline's ``pred_decode``: one grasp per seed from the network's end points."""

from __future__ import annotations

import numpy as np
import torch

from tracking_zoo.conventions import GRASP_ARRAY_LEN, GRIPPER_HEIGHT, MAX_GRASP_WIDTH

from .loss import MAX_TOLERANCE
from .views import viewpoint_to_matrix


@torch.no_grad()
def pred_decode(out: dict, depth_step: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """End points -> grasp arrays (B, Ns, 17) float64 in graspnet layout and objectness (B, Ns) bool.

    Per seed: angle = argmax angle class x pi / A; the depth with the best score at
    that angle ((d + 1) x 1 cm); width = clamp(1.2 x pred, 0, 0.1); score = score x
    tolerance / 0.05; height 0.02; object id -1. Every seed is kept; the mask says which
    ones the network calls an object (objectness argmax == 1).
    """
    score = out["grasp_score_pred"].float()  # (B, A, Ns, D)
    b, a, ns, d = score.shape
    angle_cls = out["grasp_angle_cls_pred"].argmax(dim=1)  # (B, Ns, D)
    pick = lambda x: torch.gather(x.float(), 1, angle_cls[:, None]).squeeze(1)  # noqa: E731  (B, Ns, D)
    s = pick(score)
    width = pick(1.2 * out["grasp_width_pred"]).clamp(0, MAX_GRASP_WIDTH)
    tol = pick(out["grasp_tolerance_pred"])
    depth_cls = s.argmax(dim=2, keepdim=True)  # (B, Ns, 1)
    take = lambda x: torch.gather(x, 2, depth_cls).squeeze(2)  # noqa: E731
    angle = take(angle_cls.float()) / a * np.pi
    s, width, tol = take(s), take(width), take(tol)
    depth = (depth_cls.squeeze(2).float() + 1) * depth_step
    approach = -out["grasp_top_view_xyz"].float().reshape(-1, 3)
    rot = viewpoint_to_matrix(approach, angle.reshape(-1)).reshape(b, ns, 9)
    arr = torch.zeros(b, ns, GRASP_ARRAY_LEN, dtype=torch.float64)
    arr[..., 0] = (s * tol / MAX_TOLERANCE).double().cpu()
    arr[..., 1] = width.double().cpu().clamp(0.0, MAX_GRASP_WIDTH)  # again in float64: 0.1f > 0.1
    arr[..., 2] = GRIPPER_HEIGHT
    arr[..., 3] = depth.double().cpu()
    arr[..., 4:13] = rot.double().cpu()
    arr[..., 13:16] = out["fp2_xyz"].double().cpu()
    arr[..., 16] = -1
    objectness = (out["objectness_score"].argmax(dim=1) == 1).cpu().numpy()
    return arr.numpy(), objectness
