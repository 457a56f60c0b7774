"""Grasp features for any grasp, detected or given (paper section 4.2, official ``CorresNet``).

Per grasp: a global scene feature (max-pooled deepest encoder features), a seed
feature (encoder features interpolated at the grasp centre), a geometric
feature (cylinder crop along the grasp's full rotation -> shared MLP ->
max-pool), an appearance feature (the crop's colours -> MLP -> average-pool),
concatenated (4 x part_dim), plus an MLP code of the 12-d pose [t, R row-major],
then reduced to the attention width. Grasps need not be among the detections.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from .encoder import PointEncoder, gather, interpolate, knn, mlp

POS_SCALE = 5.0  # t in m is ~0.1-1; scaling brings the pose MLP's input to O(1)


@dataclass
class SceneCode:
    """Encoder output for B frames: seed_xyz (B, S, 3), seeds (B, S, C), glob (B, C)."""

    seed_xyz: torch.Tensor
    seeds: torch.Tensor
    glob: torch.Tensor


def cylinder_crop(
    xyz: torch.Tensor,
    rgb: torch.Tensor,
    R: torch.Tensor,
    t: torch.Tensor,
    radius: float = 0.05,
    hmin: float = -0.02,
    hmax: float = 0.06,
    samples: int = 64,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Points of a cylinder along each grasp's approach axis, in the grasp frame.

    xyz, rgb (B, N, 3); R (B, M, 3, 3); t (B, M, 3). The cylinder is hmin <= x <=
    hmax, y^2 + z^2 <= radius^2 in grasp coordinates (p - t)^T R (not normalised).
    Returns local (B, M, S, 3) m, colours (B, M, S, 3), valid (B, M, S) bool; the
    nearest points to the centre come first, empty slots repeat the first one.
    """
    B, N, _ = xyz.shape
    k = min(N, 2 * samples)
    _, idx = knn(t, xyz, k)  # candidates: the nearest points to the centre
    local = torch.einsum("bmji,bmkj->bmki", R, gather(xyz, idx) - t[:, :, None, :])
    inside = (local[..., 0] >= hmin) & (local[..., 0] <= hmax) & (local[..., 1:].pow(2).sum(-1) <= radius**2)
    order = torch.arange(k, device=xyz.device).expand_as(inside)
    key = torch.where(inside, order, order + k)
    sel = key.topk(min(samples, k), dim=-1, largest=False).indices  # (B, M, S)
    valid = torch.gather(inside, -1, sel)
    first = sel[..., :1].expand_as(sel)
    sel = torch.where(valid, sel, first)
    loc = torch.gather(local, 2, sel[..., None].expand(-1, -1, -1, 3))
    col = gather(rgb, torch.gather(idx, -1, sel))
    if sel.shape[-1] < samples:  # fewer points than samples in the whole cloud
        pad = samples - sel.shape[-1]
        loc = torch.cat([loc, loc[..., :1, :].expand(-1, -1, pad, -1)], 2)
        col = torch.cat([col, col[..., :1, :].expand(-1, -1, pad, -1)], 2)
        valid = torch.cat([valid, torch.zeros_like(valid[..., :1]).expand(-1, -1, pad)], 2)
    return loc, col, valid


def pose_vector(R: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    """The 12-d pose code input [t * POS_SCALE, R row-major]: R (..., 3, 3), t (..., 3) -> (..., 12)."""
    return torch.cat([t * POS_SCALE, R.flatten(-2)], -1)


def signed_log(x: torch.Tensor) -> torch.Tensor:
    """sign(x) log(1 + |x|), elementwise: heavy-tailed detector features (any shape) brought to a few units."""
    return torch.sign(x) * torch.log1p(x.abs())


class GraspFeatureNet(nn.Module):
    """Encoder + per-grasp feature head.

    ``encode(xyz, rgb)`` runs once per frame; ``forward(scene, crop_xyz, crop_rgb, R, t)``
    gives (B, M, model_dim) features for any grasps (R (B, M, 3, 3), t (B, M, 3)).
    """

    def __init__(
        self,
        part_dim: int = 64,
        model_dim: int = 128,
        crop_samples: int = 64,
        crop_radius: float = 0.05,
        crop_hmin: float = -0.02,
        crop_hmax: float = 0.06,
        detector_feature_dim: int = 0,
        detector_feature_log: bool = False,
    ) -> None:
        super().__init__()
        self.crop = dict(radius=crop_radius, hmin=crop_hmin, hmax=crop_hmax, samples=crop_samples)
        self.encoder = PointEncoder(part_dim)
        self.geom = mlp([3, 32, part_dim])
        self.colour = mlp([3, 16, part_dim])
        self.pose = mlp([12, 2 * part_dim, 4 * part_dim], last_act=False)
        nn.init.zeros_(self.pose[-1].bias)
        self.reduce = mlp([4 * part_dim, max(2 * part_dim, model_dim), model_dim], last_act=False)
        # Adapters for a detector's own features (Detections.seed_features / global_feature).
        self.det_seed = nn.Linear(detector_feature_dim, part_dim) if detector_feature_dim else None
        self.det_glob = nn.Linear(detector_feature_dim, part_dim) if detector_feature_dim else None
        self.det_log = detector_feature_log

    def encode(self, xyz: torch.Tensor, rgb: torch.Tensor) -> SceneCode:
        """xyz, rgb (B, N, 3) -> SceneCode."""
        seed_xyz, seeds, glob = self.encoder(xyz, rgb)
        return SceneCode(seed_xyz, seeds, glob)

    def forward(
        self,
        scene: SceneCode | None,
        crop_xyz: torch.Tensor,
        crop_rgb: torch.Tensor,
        R: torch.Tensor,
        t: torch.Tensor,
        use_global: bool | torch.Tensor = True,
        det_seeds: torch.Tensor | None = None,
        det_glob: torch.Tensor | None = None,
        use_pose: bool = True,
    ) -> torch.Tensor:
        """Grasp features (B, M, model_dim).

        scene: this frame's SceneCode (None when det_seeds/det_glob are given);
        use_global: False, or a (B,) float mask, zeroes the global part (ablation).
        det_seeds (B, M, Cd) / det_glob (B, Cd): a detector's features instead of the encoder's.
        use_pose: False leaves out the 12-d pose code (features without the grasp's absolute pose).
        """
        x = self.parts(scene, crop_xyz, crop_rgb, R, t, use_global, det_seeds, det_glob)
        return self.finish(x, R, t, use_pose)

    def parts(
        self,
        scene: SceneCode | None,
        crop_xyz: torch.Tensor,
        crop_rgb: torch.Tensor,
        R: torch.Tensor,
        t: torch.Tensor,
        use_global: bool | torch.Tensor = True,
        det_seeds: torch.Tensor | None = None,
        det_glob: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """The four concatenated parts (B, M, 4 * part_dim) [global, seed, geometric, appearance];
        arguments as in ``forward``. They do not change when the grasp and its cloud move together."""
        B, M = t.shape[:2]
        if det_seeds is not None:
            if self.det_seed is None:
                raise ValueError("this model was built without detector_feature_dim; cannot use detector features")
            if self.det_log:
                det_seeds, det_glob = signed_log(det_seeds), signed_log(det_glob)
            seed, glob = self.det_seed(det_seeds), self.det_glob(det_glob)
        else:
            seed, glob = interpolate(t, scene.seed_xyz, scene.seeds), scene.glob
        if isinstance(use_global, torch.Tensor):
            glob = glob * use_global[:, None]
        elif not use_global:
            glob = torch.zeros_like(glob)
        loc, col, valid = cylinder_crop(crop_xyz, crop_rgb, R, t, **self.crop)
        v = valid[..., None].float()
        g = self.geom(loc / self.crop["radius"])
        g = (g * v).max(dim=2).values  # ReLU outputs are >= 0, so zeroed empty slots never win
        c = (self.colour(col - 0.5) * v).sum(2) / v.sum(2).clamp(min=1.0)
        return torch.cat([glob[:, None, :].expand(-1, M, -1), seed, g, c], -1)

    def finish(self, x: torch.Tensor, R: torch.Tensor, t: torch.Tensor, use_pose: bool = True) -> torch.Tensor:
        """Parts x (B, M, 4 * part_dim) + the pose code of R (B, M, 3, 3), t (B, M, 3) -> features (B, M, model_dim)."""
        return self.reduce(x + self.pose(pose_vector(R, t)) if use_pose else x)
