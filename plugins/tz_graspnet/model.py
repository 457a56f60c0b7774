"""The GraspNet-baseline network: backbone, ApproachNet, CloudCrop, OperationNet, ToleranceNet.

Layer widths and counts follow graspnet-baseline (``official-code-notes.md``
section 2.1); every size is a field of :class:`tz_graspnet.NetConfig`. The
forward pass returns a dict of named tensors in the official ``end_points``
style, so that labels, loss and decoding read the same names.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from tracking_zoo.pointnet import ops
from tracking_zoo.pointnet.backbone import BackboneConfig, Pointnet2Backbone, SharedMLP

from . import NetConfig
from .views import grasp_views, viewpoint_to_matrix


def backbone_config(cfg: NetConfig) -> BackboneConfig:
    """The backbone part of a :class:`NetConfig`."""
    return BackboneConfig(
        npoints=list(cfg.sa_npoints),
        radii=list(cfg.sa_radii),
        nsamples=list(cfg.sa_nsamples),
        sa_mlps=[list(m) for m in cfg.sa_mlps],
        fp_mlps=[list(m) for m in cfg.fp_mlps],
    )


class ApproachNet(nn.Module):
    """Seed features (B, C, Ns) -> objectness logits (B, 2, Ns), view scores (B, Ns, V), top view and its rotation.

    graspnet's Conv(C->C, BN, ReLU) -> Conv(C->2+V, BN, ReLU) -> Conv(2+V->2+V), written channels-last.
    """

    def __init__(self, num_views: int, dim: int) -> None:
        super().__init__()
        self.num_views = num_views
        self.mlp = SharedMLP([dim, dim, 2 + num_views])
        self.head = nn.Linear(2 + num_views, 2 + num_views)
        self.register_buffer("views", torch.from_numpy(grasp_views(num_views)), persistent=False)

    def forward(self, features: torch.Tensor, out: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        x = self.head(self.mlp(features.transpose(1, 2)))  # (B, Ns, 2 + V)
        b, ns, _ = x.shape
        out["objectness_score"] = x[..., :2].transpose(1, 2)
        view_score = x[..., 2:].contiguous()  # (B, Ns, V)
        out["view_score"] = view_score
        top_score, top_inds = view_score.max(dim=2)
        top_xyz = self.views[top_inds]  # (B, Ns, 3)
        rot = viewpoint_to_matrix(-top_xyz.reshape(-1, 3), torch.zeros(b * ns, device=x.device)).reshape(b, ns, 3, 3)
        out["grasp_top_view_inds"], out["grasp_top_view_score"] = top_inds, top_score
        out["grasp_top_view_xyz"], out["grasp_top_view_rot"] = top_xyz, rot
        return out


class CloudCrop(nn.Module):
    """Cylinder crops around each seed along its view, one per depth, through a shared MLP and max-pooled.

    ``forward(seed_xyz (B, Ns, 3), cloud (B, N, 3), rot (B, Ns, 3, 3))`` -> (B, Ns, D, mlp[-1]) channels-last.
    Cropped points are expressed in the seed's view frame (R^T (p - c)), not normalised.
    """

    def __init__(self, nsample: int, radius: float, hmin: float, hmaxs: list[float], mlp: list[int]) -> None:
        super().__init__()
        self.nsample, self.radius, self.hmin, self.hmaxs = nsample, radius, hmin, list(hmaxs)
        self.mlp = SharedMLP([3, *mlp])

    def forward(
        self, seed_xyz: torch.Tensor, cloud: torch.Tensor, rot: torch.Tensor, nsample: int | None = None
    ) -> torch.Tensor:
        k = nsample or self.nsample
        idxs = ops.cylinder_query(self.radius, self.hmin, self.hmaxs, k, cloud, seed_xyz, rot)
        idx = torch.stack(idxs, dim=2)  # (B, Ns, D, k)
        local = ops.index_points(cloud, idx) - seed_xyz[:, :, None, None]  # (B, Ns, D, k, 3)
        local = torch.einsum("bnpkd,bndj->bnpkj", local, rot)  # R^T (p - c)
        return self.mlp(local).max(dim=3).values


class OperationNet(nn.Module):
    """Crop features (B, Ns, D, C) -> score, angle-class and width predictions, each (B, A, Ns, D).

    graspnet's Conv(C->128, BN, ReLU) -> Conv(128->128, BN, ReLU) -> Conv(128->3A), channels-last.
    """

    def __init__(self, num_angles: int, dim: int, hidden: int = 128, outputs: int = 3) -> None:
        super().__init__()
        self.num_angles = num_angles
        self.mlp = SharedMLP([dim, hidden, hidden])
        self.head = nn.Linear(hidden, outputs * num_angles)

    def run(self, feats: torch.Tensor) -> torch.Tensor:
        return self.head(self.mlp(feats)).permute(0, 3, 1, 2)  # (B, outputs*A, Ns, D)

    def forward(self, feats: torch.Tensor, out: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        x, a = self.run(feats), self.num_angles
        out["grasp_score_pred"], out["grasp_angle_cls_pred"], out["grasp_width_pred"] = x[:, :a], x[:, a : 2 * a], x[:, 2 * a : 3 * a]
        return out


class ToleranceNet(OperationNet):
    """Crop features (B, Ns, D, C) -> tolerance predictions (B, A, Ns, D)."""

    def __init__(self, num_angles: int, dim: int, hidden: int = 128) -> None:
        super().__init__(num_angles, dim, hidden, outputs=1)

    def forward(self, feats: torch.Tensor, out: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        out["grasp_tolerance_pred"] = self.run(feats)
        return out


class GraspNet(nn.Module):
    """The whole network. ``forward(xyz (B, N, 3), labels=None, npoints=None, crop_nsample=None)`` -> end points.

    With ``labels`` (see :func:`tz_graspnet.labels.process_grasp_labels`), the crops are
    centred on the matched ground-truth grasp points along the matched template views,
    as in training; without, on the seeds along the predicted top views.
    """

    def __init__(self, cfg: NetConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.backbone = Pointnet2Backbone(backbone_config(cfg))
        dim = self.backbone.out_dim
        self.approach = ApproachNet(cfg.num_views, dim)
        self.crop = CloudCrop(cfg.crop_nsample, cfg.crop_radius, cfg.crop_hmin, list(cfg.crop_hmax), list(cfg.crop_mlp))
        self.operation = OperationNet(cfg.num_angles, cfg.crop_mlp[-1])
        self.tolerance = ToleranceNet(cfg.num_angles, cfg.crop_mlp[-1])
        if len(cfg.crop_hmax) != cfg.num_depths:
            raise ValueError(f"crop_hmax has {len(cfg.crop_hmax)} depths, num_depths is {cfg.num_depths}")

    def forward(
        self,
        xyz: torch.Tensor,
        labels: list | None = None,
        npoints: list[int] | None = None,
        crop_nsample: int | None = None,
        objects_only: bool = False,
    ) -> dict[str, torch.Tensor]:
        """End points; ``objects_only`` (inference) crops only the seeds the objectness head calls
        objects (in any batch item): the others get zero crop features and operation outputs."""
        out = self.backbone(xyz, None, npoints)
        out = self.approach(out["fp2_features"], out)
        if labels is not None:
            from .labels import match_grasp_view_and_label, process_grasp_labels

            out = process_grasp_labels(out, labels, self.cfg)
            rot, out = match_grasp_view_and_label(out)
            centres = out["batch_grasp_point"]
        else:
            rot, centres = out["grasp_top_view_rot"], out["fp2_xyz"]
        ns = centres.shape[1]
        keep = None
        if objects_only and labels is None:
            keep = torch.nonzero((out["objectness_score"].argmax(dim=1) == 1).any(dim=0)).squeeze(1)
        if keep is None or len(keep) == ns:
            return self._heads(self.crop(centres, xyz, rot.detach(), crop_nsample), out)
        part = self._heads(self.crop(centres[:, keep], xyz, rot[:, keep].detach(), crop_nsample), {})
        for key, v in part.items():  # seeds on axis 1 (crop features) or 2 (head outputs): zeros elsewhere
            axis = 1 if key == "crop_features" else 2
            full = v.new_zeros(*v.shape[:axis], ns, *v.shape[axis + 1:])
            full.index_copy_(axis, keep, v)
            out[key] = full
        return out

    def _heads(self, feats: torch.Tensor, out: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Crop features (B, Ns, D, C) -> ``out`` with them and the operation and tolerance outputs."""
        out["crop_features"] = feats
        return self.tolerance(feats, self.operation(feats, out))


def count_parameters(net: nn.Module) -> int:
    """Number of learned parameters."""
    return int(sum(np.prod(p.shape) for p in net.parameters()))
