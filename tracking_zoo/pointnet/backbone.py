"""PointNet++ set-abstraction (SA) and feature-propagation (FP) layers and graspnet's backbone.

The backbone is graspnet-baseline's: SA1-SA4 (each groups with ``use_xyz`` and
``normalize_xyz``, so three extra input channels) and FP1-FP2 back up to the
SA2 points, which are the seeds. Point counts, radii, sample counts and MLP
widths come from :class:`BackboneConfig`; the learned weights depend only on
the MLP widths, so point counts may change between training and inference.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
from torch import nn
import torch.nn.functional as F

from . import ops


class SharedMLP(nn.Module):
    """Per-point MLP on channels-last tensors: widths [c0, ..., ck] -> Linear + BatchNorm + ReLU per layer.

    ``forward(x (..., c0))`` -> ``(..., ck)``. Equivalent to PointNet++'s 1x1
    convolutions with batch norm; in eval mode the batch norm is folded into the
    linear weights on the fly (one matmul per layer, ~2x faster on CPU than conv2d).
    """

    def __init__(self, widths: list[int]) -> None:
        super().__init__()
        self.linears = nn.ModuleList(nn.Linear(a, b, bias=False) for a, b in zip(widths[:-1], widths[1:]))
        self.norms = nn.ModuleList(nn.BatchNorm1d(b) for b in widths[1:])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        shape = x.shape
        h = x.reshape(-1, shape[-1])
        for lin, bn in zip(self.linears, self.norms):
            if self.training:
                h = torch.relu(bn(lin(h)))
            else:
                scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
                h = torch.relu_(F.linear(h, lin.weight * scale[:, None], bn.bias - bn.running_mean * scale))
        return h.reshape(*shape[:-1], h.shape[-1])


class SetAbstraction(nn.Module):
    """Ball-query grouping around given centres, a shared MLP and max-pooling.

    ``forward(xyz (B, N, 3), features (B, C, N) | None, new_xyz (B, M, 3))``
    -> ``(B, mlp[-1], M)``. Grouped offsets are divided by the radius and come
    first in the channels, then the grouped features.
    """

    def __init__(self, radius: float, nsample: int, mlp: list[int]) -> None:
        super().__init__()
        self.radius, self.nsample = radius, nsample
        self.mlp = SharedMLP([mlp[0] + 3, *mlp[1:]])

    def forward(self, xyz: torch.Tensor, features: torch.Tensor | None, new_xyz: torch.Tensor) -> torch.Tensor:
        idx = ops.ball_query(self.radius, self.nsample, xyz, new_xyz)  # (B, M, K)
        grouped = (ops.index_points(xyz, idx) - new_xyz[:, :, None]) / self.radius  # (B, M, K, 3)
        if features is not None:
            grouped = torch.cat([grouped, ops.index_points(features.transpose(1, 2), idx)], dim=-1)
        return self.mlp(grouped).max(dim=2).values.transpose(1, 2)


class FeaturePropagation(nn.Module):
    """Three-NN inverse-distance interpolation from known to unknown points, skip concat, shared MLP.

    ``forward(unknown (B, n, 3), known (B, m, 3), unknown_feats (B, C1, n), known_feats (B, C2, m))``
    -> ``(B, mlp[-1], n)``.
    """

    def __init__(self, mlp: list[int]) -> None:
        super().__init__()
        self.mlp = SharedMLP(mlp)

    def forward(
        self, unknown: torch.Tensor, known: torch.Tensor, unknown_feats: torch.Tensor, known_feats: torch.Tensor
    ) -> torch.Tensor:
        dist, idx = ops.three_nn(unknown, known)
        interp = ops.three_interpolate(known_feats, idx, ops.inverse_distance_weights(dist))
        return self.mlp(torch.cat([interp, unknown_feats], dim=1).transpose(1, 2)).transpose(1, 2)


@dataclass
class BackboneConfig:
    """Sizes of the SA/FP layers (graspnet-baseline's defaults).

    ``npoints`` are the SA centre counts; they must decrease. ``input_dim`` is the
    number of per-point feature channels besides xyz (graspnet uses 0).
    """

    npoints: list[int] = field(default_factory=lambda: [2048, 1024, 512, 256])
    radii: list[float] = field(default_factory=lambda: [0.04, 0.1, 0.2, 0.3])
    nsamples: list[int] = field(default_factory=lambda: [64, 32, 16, 16])
    sa_mlps: list[list[int]] = field(
        default_factory=lambda: [[64, 64, 128], [128, 128, 256], [128, 128, 256], [128, 128, 256]]
    )
    fp_mlps: list[list[int]] = field(default_factory=lambda: [[256, 256], [256, 256]])
    input_dim: int = 0


class Pointnet2Backbone(nn.Module):
    """graspnet's PointNet++ backbone: SA1-SA4, FP1 (SA4 -> SA3), FP2 (SA3 -> SA2).

    ``forward(xyz (B, N, 3), features (B, input_dim, N) | None)`` returns a dict:
    ``sa{i}_xyz`` (B, n_i, 3), ``sa{i}_features``, ``sa1_inds`` (B, n_1) indices into the input,
    ``fp2_xyz`` (B, n_2, 3) = the seeds, ``fp2_features`` (B, 256, n_2), ``fp2_inds`` (B, n_2)
    indices of the seeds in the input, ``global_feature`` (B, 256) max-pooled SA4 features.

    Only one farthest-point sampling runs: FPS started at index 0 over an FPS-ordered
    set returns that set's prefix, so SA2-SA4's centres are prefixes of SA1's
    (graspnet-baseline relies on the same fact for ``fp2_inds``).
    """

    def __init__(self, cfg: BackboneConfig | None = None) -> None:
        super().__init__()
        cfg = cfg or BackboneConfig()
        if len(cfg.npoints) != 4 or any(a < b for a, b in zip(cfg.npoints, cfg.npoints[1:])):
            raise ValueError(f"backbone npoints must be 4 non-increasing counts, got {cfg.npoints}")
        self.cfg = cfg
        cin = cfg.input_dim
        self.sa = nn.ModuleList()
        for r, k, mlp in zip(cfg.radii, cfg.nsamples, cfg.sa_mlps):
            self.sa.append(SetAbstraction(r, k, [cin, *mlp]))
            cin = mlp[-1]
        c3, c4 = cfg.sa_mlps[2][-1], cfg.sa_mlps[3][-1]
        self.fp1 = FeaturePropagation([c3 + c4, *cfg.fp_mlps[0]])
        self.fp2 = FeaturePropagation([cfg.sa_mlps[1][-1] + cfg.fp_mlps[0][-1], *cfg.fp_mlps[1]])
        self.out_dim = cfg.fp_mlps[1][-1]
        self.global_dim = c4

    def forward(
        self, xyz: torch.Tensor, features: torch.Tensor | None = None, npoints: list[int] | None = None
    ) -> dict[str, torch.Tensor]:
        """Run the backbone; ``npoints`` overrides the config's SA centre counts for this call."""
        npoints = list(npoints or self.cfg.npoints)
        if npoints[0] > xyz.shape[1]:
            raise ValueError(f"SA1 needs {npoints[0]} points, the cloud has {xyz.shape[1]}")
        inds = ops.furthest_point_sample(xyz, npoints[0]).to(xyz.device)
        out: dict[str, torch.Tensor] = {"input_xyz": xyz, "sa1_inds": inds}
        centres = ops.index_points(xyz, inds)
        prev_xyz, prev_feat = xyz, features
        for i, (sa, n) in enumerate(zip(self.sa, npoints), start=1):
            new_xyz = centres[:, :n].contiguous()
            prev_feat = sa(prev_xyz, prev_feat, new_xyz)
            prev_xyz = new_xyz
            out[f"sa{i}_xyz"], out[f"sa{i}_features"] = new_xyz, prev_feat
        f = self.fp1(out["sa3_xyz"], out["sa4_xyz"], out["sa3_features"], out["sa4_features"])
        f = self.fp2(out["sa2_xyz"], out["sa3_xyz"], out["sa2_features"], f)
        out["fp2_features"], out["fp2_xyz"] = f, out["sa2_xyz"]
        out["fp2_inds"] = inds[:, : npoints[1]]
        out["global_feature"] = out["sa4_features"].max(dim=-1).values
        return out
