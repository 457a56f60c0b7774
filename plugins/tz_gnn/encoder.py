"""The tracker's own small point-cloud encoder (a two-level PointNet++), trained with it.

Written locally because ``tracking_zoo/pointnet`` did not exist when training had
to start; its job is only to give seed features (interpolated at any grasp
centre) and a global scene feature (max-pooled deepest features). Neighbour
search is brute force (``torch.cdist`` + ``topk``), which is fast at these sizes
on a CPU and needs no compiled extension.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn


def farthest_point_sample(xyz: torch.Tensor, n: int) -> torch.Tensor:
    """Indices (B, n) of farthest-point samples of xyz (B, N, 3), starting at index 0 (deterministic).

    The order of the returned samples is unspecified (the set is what matters
    downstream). On the CPU open3d's C++ implementation is ~10x faster than a
    Python loop; its points are mapped back to indices with a KD-tree.
    """
    B, N, _ = xyz.shape
    n = min(n, N)
    x = xyz.detach().cpu().numpy().astype(np.float64)
    try:
        import open3d as o3d
        from scipy.spatial import cKDTree
    except ImportError:  # pragma: no cover - open3d is a dependency of the plugin
        o3d = None
    if o3d is not None:
        out = []
        for b in range(B):
            pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(x[b]))
            pts = np.asarray(pc.farthest_point_down_sample(n, 0).points)
            out.append(cKDTree(x[b]).query(pts)[1])
        return torch.as_tensor(np.stack(out), dtype=torch.long, device=xyz.device)
    idx = np.zeros((B, n), dtype=np.int64)
    dist = np.full((B, N), np.inf)
    cur = np.zeros(B, dtype=np.int64)
    ar = np.arange(B)
    for i in range(n):
        idx[:, i] = cur
        np.minimum(dist, ((x - x[ar, cur][:, None, :]) ** 2).sum(-1), out=dist)
        cur = dist.argmax(-1)
    return torch.as_tensor(idx, device=xyz.device)


def gather(x: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """Gather rows: x (B, N, C), idx (B, ...) -> (B, ..., C)."""
    B = x.shape[0]
    flat = idx.reshape(B, -1)
    out = torch.gather(x, 1, flat[..., None].expand(-1, -1, x.shape[-1]))
    return out.reshape(*idx.shape, x.shape[-1])


def knn(query: torch.Tensor, xyz: torch.Tensor, k: int) -> tuple[torch.Tensor, torch.Tensor]:
    """k nearest neighbours of query (B, Q, 3) in xyz (B, N, 3): distances and indices (B, Q, k), nearest first.

    On the CPU a scipy KD-tree is several times faster than ``topk`` over a full
    distance matrix; the indices carry no gradient, and distances are recomputed
    in torch so that they do.
    """
    k = min(k, xyz.shape[1])
    if xyz.device.type == "cpu":
        from scipy.spatial import cKDTree

        q, x = query.detach().numpy(), xyz.detach().numpy()
        idx = torch.as_tensor(np.stack([cKDTree(x[b]).query(q[b], k=k)[1].reshape(q.shape[1], k) for b in range(len(x))]))
    else:
        idx = torch.cdist(query, xyz).topk(k, dim=-1, largest=False).indices
    d = (gather(xyz, idx) - query[:, :, None, :]).norm(dim=-1)
    return d, idx


def knn_in_radius(query: torch.Tensor, xyz: torch.Tensor, k: int, radius: float) -> torch.Tensor:
    """k nearest neighbours (B, Q, k) of query (B, Q, 3) in xyz (B, N, 3); those beyond radius -> the nearest one.

    The replacement mimics ball query's padding with the first found point.
    """
    d, idx = knn(query, xyz, k)
    far = d > radius
    return torch.where(far, idx[..., :1].expand_as(idx), idx)


def interpolate(query: torch.Tensor, xyz: torch.Tensor, feats: torch.Tensor) -> torch.Tensor:
    """3-NN inverse-distance interpolation of feats (B, N, C) at query (B, Q, 3) -> (B, Q, C)."""
    d, idx = knn(query, xyz, 3)
    w = 1.0 / (d + 1e-8)
    w = w / w.sum(-1, keepdim=True)
    return (gather(feats, idx) * w[..., None]).sum(-2)


def mlp(dims: list[int], last_act: bool = True) -> nn.Sequential:
    """Linear layers with ReLU between (and after the last one when last_act)."""
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(dims[:-1], dims[1:])):
        layers.append(nn.Linear(a, b))
        if last_act or i < len(dims) - 2:
            layers.append(nn.ReLU(inplace=True))
    return nn.Sequential(*layers)


class SetAbstraction(nn.Module):
    """FPS centres, k-NN groups within a radius, shared MLP, max-pool."""

    def __init__(self, n_centres: int, radius: float, k: int, dims: list[int]) -> None:
        super().__init__()
        self.n_centres, self.radius, self.k = n_centres, radius, k
        self.mlp = mlp(dims)

    def forward(self, xyz: torch.Tensor, feats: torch.Tensor | None) -> tuple[torch.Tensor, torch.Tensor]:
        """xyz (B, N, 3), feats (B, N, C) or None -> centres (B, S, 3), features (B, S, C')."""
        centres = gather(xyz, farthest_point_sample(xyz, self.n_centres))
        nb = knn_in_radius(centres, xyz, self.k, self.radius)
        local = (gather(xyz, nb) - centres[:, :, None, :]) / self.radius
        x = local if feats is None else torch.cat([local, gather(feats, nb)], -1)
        return centres, self.mlp(x).max(dim=2).values


class PointEncoder(nn.Module):
    """Two set-abstraction levels + one feature-propagation level.

    forward(xyz (B, N, 3), rgb (B, N, 3)) -> (seed_xyz (B, S1, 3), seed_feats (B, S1, C), global (B, C)).
    """

    def __init__(self, out_dim: int = 64, sa1: int = 512, sa2: int = 128) -> None:
        super().__init__()
        self.sa1 = SetAbstraction(sa1, 0.04, 32, [6, 32, 32, 64])
        self.sa2 = SetAbstraction(sa2, 0.12, 16, [3 + 64, 64, 128])
        self.fp = mlp([128 + 64, 128, out_dim])
        self.glob = mlp([128, out_dim], last_act=False)

    def forward(self, xyz: torch.Tensor, rgb: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        c1, f1 = self.sa1(xyz, rgb - 0.5)
        c2, f2 = self.sa2(c1, f1)
        seed = self.fp(torch.cat([f1, interpolate(c1, c2, f2)], -1))
        return c1, seed, self.glob(f2.max(dim=1).values)
