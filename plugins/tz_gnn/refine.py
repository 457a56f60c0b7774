"""Memory-augmented refinement (paper section 4.3, official ``memory_module.py``).

A window of L frames: the reference (target) frame, L-2 frames sampled from the
memory pool and the current frame. Each of the L-1 non-reference frames'
grasp features is concatenated with the reference feature (target
conditioning), fused by an MLP, given a sinusoidal temporal encoding and passed
through a pre-norm Transformer whose mask is causal over frames (a frame sees
itself and earlier frames only). The output is a pose update for every one of
the L-1 frames, historical and current: rotation in the 6D representation
(``roma.special_gramschmidt``) and a translation offset, both in the input
grasp's frame, starting at the identity.

With ``geometry > 0`` the refiner also gets the raw geometry it is to correct:
each frame's cylinder crop (the points in the input grasp's frame) and the
target's reference crop, each through a PointNet of its own (shared MLP +
masked max-pool), so that what the correction needs is not lost to the grasp
features, which the contrastive loss trains to look alike within 3 cm / 45 deg.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

T_SCALE = 0.03  # m; the translation head's output is in units of 3 cm
IDENTITY_6D = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)  # rows of the (3, 2) matrix [[1,0],[0,1],[0,0]]


def rotation_from_6d(x: torch.Tensor) -> torch.Tensor:
    """6D rotation code (..., 6) (a (3, 2) matrix, row-major) -> rotation (..., 3, 3) by Gram-Schmidt."""
    import roma

    return roma.special_gramschmidt(x.reshape(*x.shape[:-1], 3, 2), epsilon=1e-8)


def rotation_to_6d(R: torch.Tensor) -> torch.Tensor:
    """Rotation (..., 3, 3) -> its 6D code (..., 6): the first two columns, row-major."""
    return R[..., :, :2].reshape(*R.shape[:-2], 6)


def sinusoidal_encoding(positions: torch.Tensor, dim: int) -> torch.Tensor:
    """Transformer positional encoding of positions (T,) -> (T, dim)."""
    half = torch.arange(0, dim, 2, dtype=torch.float32, device=positions.device)
    freq = torch.exp(-math.log(10000.0) * half / dim)
    ang = positions.float()[:, None] * freq[None, :]
    pe = torch.zeros(len(positions), dim, device=positions.device)
    pe[:, 0::2] = torch.sin(ang)
    pe[:, 1::2] = torch.cos(ang[:, : dim // 2])
    return pe


def causal_mask(T: int, device: torch.device | None = None) -> torch.Tensor:
    """(T, T) bool, True where frame i may attend to frame j (j <= i)."""
    return torch.ones(T, T, dtype=torch.bool, device=device).tril()


class TemporalLayer(nn.Module):
    """Pre-norm Transformer block: x += Attn(LN x, mask); x += FF(LN x)."""

    def __init__(self, dim: int, heads: int, mlp_dim: int) -> None:
        super().__init__()
        self.heads = heads
        self.norm1, self.norm2 = nn.LayerNorm(dim), nn.LayerNorm(dim)
        self.qkv = nn.Linear(dim, 3 * dim, bias=False)
        self.out = nn.Linear(dim, dim)
        self.ff = nn.Sequential(nn.Linear(dim, mlp_dim), nn.GELU(), nn.Linear(mlp_dim, dim))

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        B, T, D = x.shape
        q, k, v = self.qkv(self.norm1(x)).view(B, T, 3, self.heads, D // self.heads).permute(2, 0, 3, 1, 4)
        a = F.scaled_dot_product_attention(q, k, v, attn_mask=mask)
        x = x + self.out(a.transpose(1, 2).reshape(B, T, D))
        return x + self.ff(self.norm2(x))


class CropCode(nn.Module):
    """PointNet of a crop: local points (..., S, 3) in m (grasp frame), valid (..., S) bool -> (..., dim)."""

    def __init__(self, dim: int, radius: float) -> None:
        super().__init__()
        self.radius = radius
        self.point = nn.Sequential(nn.Linear(3, 64), nn.ReLU(inplace=True), nn.Linear(64, 128), nn.ReLU(inplace=True))
        self.out = nn.Linear(128, dim)

    def forward(self, local: torch.Tensor, valid: torch.Tensor) -> torch.Tensor:
        h = self.point(local / self.radius) * valid[..., None].float()  # ReLU >= 0: zeroed slots never win the max
        return self.out(h.max(dim=-2).values)


class Refiner(nn.Module):
    """Target-conditioned temporal refinement.

    forward(ref (B, D), seq (B, T, D), R (B, T, 3, 3), t (B, T, 3), positions (T,), crops)
    -> refined R (B, T, 3, 3), t (B, T, 3), for T = L - 1 frames ordered oldest first.
    crops (with ``geometry > 0``, else ignored): (ref_local (B, S, 3), ref_valid (B, S),
    seq_local (B, T, S, 3), seq_valid (B, T, S)), the target's reference crop and each
    frame's crop at its input pose (``features.cylinder_crop``).
    """

    def __init__(self, in_dim: int = 128, dim: int = 128, layers: int = 2, heads: int = 4, max_len: int = 16,
                 geometry: int = 0, crop_radius: float = 0.05) -> None:
        super().__init__()
        if dim % heads:
            raise ValueError(f"temporal width {dim} is not divisible by {heads} heads")
        self.dim, self.max_len, self.geometry = dim, max_len, geometry
        self.crop_code = CropCode(geometry, crop_radius) if geometry else None
        fused = 2 * in_dim + 3 * geometry  # [ref, frame, ref crop, frame crop, their difference]
        self.fuse = nn.Sequential(nn.Linear(fused, 2 * dim), nn.ReLU(inplace=True), nn.Linear(2 * dim, dim))
        self.layers = nn.ModuleList(TemporalLayer(dim, heads, 2 * dim) for _ in range(layers))
        self.norm = nn.LayerNorm(dim)
        self.to_rot = nn.Sequential(nn.Linear(dim, dim), nn.ReLU(inplace=True), nn.Linear(dim, 6))
        self.to_t = nn.Sequential(nn.Linear(dim, dim), nn.ReLU(inplace=True), nn.Linear(dim, 3))
        for head, bias in ((self.to_rot, IDENTITY_6D), (self.to_t, (0.0, 0.0, 0.0))):
            nn.init.zeros_(head[-1].weight)
            with torch.no_grad():
                head[-1].bias.copy_(torch.tensor(bias))

    def forward(
        self, ref: torch.Tensor, seq: torch.Tensor, R: torch.Tensor, t: torch.Tensor, positions: torch.Tensor | None = None,
        crops: tuple | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        B, T, _ = seq.shape
        if positions is None:
            positions = torch.arange(T, device=seq.device)
        parts = [ref[:, None, :].expand(-1, T, -1), seq]
        if self.crop_code is not None:
            if crops is None:
                raise ValueError("this refiner was built with geometry > 0 and needs the crops")
            ref_local, ref_valid, seq_local, seq_valid = crops
            g_ref = self.crop_code(ref_local, ref_valid)[:, None, :].expand(-1, T, -1)
            g_seq = self.crop_code(seq_local, seq_valid)
            parts += [g_ref, g_seq, g_seq - g_ref]
        x = self.fuse(torch.cat(parts, -1))
        x = x + sinusoidal_encoding(positions.clamp(max=self.max_len - 1), self.dim)[None]
        mask = causal_mask(T, seq.device)
        for layer in self.layers:
            x = layer(x, mask)
        x = self.norm(x)
        dR = rotation_from_6d(self.to_rot(x))
        dt = self.to_t(x) * T_SCALE
        return R @ dR, t + torch.einsum("btij,btj->bti", R, dt)
