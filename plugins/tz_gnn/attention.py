"""Attentional GNN over two grasp sets (SuperGlue layout; paper section 4.2, official ``att_gnn.py``).

Self- and cross-attention layers interleaved N_c times; each layer is post-norm
``x <- LN(x + MHA(x, src)); x <- LN(x + MLP(x))`` with MLP (d, 4d, d). Unlike the
official code (two LayerNorms shared by all layers) every layer has its own norms.
Correspondence scores are S = <f1, f2> / d between the projected descriptors.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


class AttentionLayer(nn.Module):
    """One multi-head attention + MLP block, post-norm; ``forward(x (B,N,d), src (B,M,d)) -> (B,N,d)``."""

    def __init__(self, dim: int, heads: int) -> None:
        super().__init__()
        if dim % heads:
            raise ValueError(f"attention width {dim} is not divisible by {heads} heads")
        self.heads = heads
        self.q, self.k, self.v, self.merge = (nn.Linear(dim, dim) for _ in range(4))
        self.norm1, self.norm2 = nn.LayerNorm(dim), nn.LayerNorm(dim)
        self.mlp = nn.Sequential(nn.Linear(dim, 4 * dim), nn.GELU(), nn.Linear(4 * dim, dim))

    def _split(self, x: torch.Tensor) -> torch.Tensor:
        B, N, D = x.shape
        return x.view(B, N, self.heads, D // self.heads).transpose(1, 2)

    def forward(self, x: torch.Tensor, src: torch.Tensor, src_valid: torch.Tensor | None = None) -> torch.Tensor:
        """src_valid (B, M) bool: which src entries exist (padding is never attended to)."""
        B, N, D = x.shape
        mask = None if src_valid is None else src_valid[:, None, None, :]
        msg = F.scaled_dot_product_attention(self._split(self.q(x)), self._split(self.k(src)), self._split(self.v(src)),
                                             attn_mask=mask)
        x = self.norm1(x + self.merge(msg.transpose(1, 2).reshape(B, N, D)))
        return self.norm2(x + self.mlp(x))

    def packed(self, x: Packed, src: Packed) -> torch.Tensor:
        """``forward`` of padded sets held as their real rows only: x, src :class:`Packed`; returns x's
        new real rows (R, d). The linear layers, norms and MLP see the real rows alone; only the
        attention itself runs on the padded layout (padding masked, so it is never attended to)."""
        B, N, D = x.valid.shape[0], x.valid.shape[1], x.rows.shape[1]
        q, k, v = x.padded(self.q(x.rows)), src.padded(self.k(src.rows)), src.padded(self.v(src.rows))
        msg = F.scaled_dot_product_attention(self._split(q), self._split(k), self._split(v),
                                             attn_mask=src.valid[:, None, None, :])
        h = self.norm1(x.rows + self.merge(msg.transpose(1, 2).reshape(B, N, D)[x.valid]))
        return self.norm2(h + self.mlp(h))


class Packed:
    """A padded set (B, N, d) held as its real rows: rows (R, d) (``valid``'s True entries, row-major) and
    valid (B, N) bool. ``padded(y)`` puts rows y (R, d') back in the (B, N, d') layout, zeros elsewhere."""

    def __init__(self, rows: torch.Tensor, valid: torch.Tensor) -> None:
        self.rows, self.valid = rows, valid

    def padded(self, y: torch.Tensor) -> torch.Tensor:
        out = y.new_zeros((*self.valid.shape, y.shape[-1]))
        out[self.valid] = y
        return out


class AttentionalGNN(nn.Module):
    """``rounds`` x (self, cross) layers, weights shared by the two sets.

    forward(a (B, Na, d), b (B, Nb, d)) -> matching descriptors (B, Na, d), (B, Nb, d).
    Cross layers read the other set's features from before the layer.
    """

    def __init__(self, dim: int = 128, rounds: int = 2, heads: int = 4) -> None:
        super().__init__()
        self.kinds = ["self", "cross"] * rounds
        self.layers = nn.ModuleList(AttentionLayer(dim, heads) for _ in self.kinds)
        self.final_proj = nn.Linear(dim, dim)

    def forward(self, a: torch.Tensor, b: torch.Tensor, valid_a: torch.Tensor | None = None,
                valid_b: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """valid_a (B, Na), valid_b (B, Nb) bool: padded sets (None: every entry is real). With both
        masks the layers run on the real rows only (``AttentionLayer.packed``): the same numbers for
        them, the padding's rows zero, less work the more padding there is."""
        if valid_a is not None and valid_b is not None:
            return self._packed(a, b, valid_a, valid_b)
        for kind, layer in zip(self.kinds, self.layers):
            src_a, src_b = (a, b) if kind == "self" else (b, a)
            va, vb = (valid_a, valid_b) if kind == "self" else (valid_b, valid_a)
            a, b = layer(a, src_a, va), layer(b, src_b, vb)
        return self.final_proj(a), self.final_proj(b)

    def _packed(self, a: torch.Tensor, b: torch.Tensor, valid_a: torch.Tensor,
                valid_b: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        pa, pb = Packed(a[valid_a], valid_a), Packed(b[valid_b], valid_b)
        for kind, layer in zip(self.kinds, self.layers):
            src_a, src_b = (pa, pb) if kind == "self" else (pb, pa)
            pa, pb = Packed(layer.packed(pa, src_a), valid_a), Packed(layer.packed(pb, src_b), valid_b)
        return pa.padded(self.final_proj(pa.rows)), pb.padded(self.final_proj(pb.rows))


def correspondence_scores(fa: torch.Tensor, fb: torch.Tensor) -> torch.Tensor:
    """S = <fa_i, fb_j> / d: fa (B, Na, d), fb (B, Nb, d) -> (B, Na, Nb)."""
    return torch.einsum("bnd,bmd->bnm", fa, fb) / fa.shape[-1]
