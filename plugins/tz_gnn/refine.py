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
"""

from __future__ import annotations

import math

import roma  # at import (the tracker's build), not in the first update: it costs about 2.4 s once
import torch
import torch.nn.functional as F
from torch import nn

T_SCALE = 0.03  # m; the translation head's output is in units of 3 cm
IDENTITY_6D = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)  # rows of the (3, 2) matrix [[1,0],[0,1],[0,0]]


def rotation_from_6d(x: torch.Tensor) -> torch.Tensor:
    """6D rotation code (..., 6) (a (3, 2) matrix, row-major) -> rotation (..., 3, 3) by Gram-Schmidt."""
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


class Refiner(nn.Module):
    """Target-conditioned temporal refinement.

    forward(ref (B, D), seq (B, T, D), R (B, T, 3, 3), t (B, T, 3), positions (T,))
    -> refined R (B, T, 3, 3), t (B, T, 3), for T = L - 1 frames ordered oldest first.
    """

    def __init__(self, in_dim: int = 128, dim: int = 128, layers: int = 2, heads: int = 4, max_len: int = 16) -> None:
        super().__init__()
        if dim % heads:
            raise ValueError(f"temporal width {dim} is not divisible by {heads} heads")
        self.dim, self.max_len = dim, max_len
        self.fuse = nn.Sequential(nn.Linear(2 * in_dim, 2 * dim), nn.ReLU(inplace=True), nn.Linear(2 * dim, dim))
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
    ) -> tuple[torch.Tensor, torch.Tensor]:
        B, T, _ = seq.shape
        if positions is None:
            positions = torch.arange(T, device=seq.device)
        x = self.fuse(torch.cat([ref[:, None, :].expand(-1, T, -1), seq], -1))
        x = x + sinusoidal_encoding(positions.clamp(max=self.max_len - 1), self.dim)[None]
        mask = causal_mask(T, seq.device)
        for layer in self.layers:
            x = layer(x, mask)
        x = self.norm(x)
        dR = rotation_from_6d(self.to_rot(x))
        dt = self.to_t(x) * T_SCALE
        return R @ dR, t + torch.einsum("btij,btj->bti", R, dt)
