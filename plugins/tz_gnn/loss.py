"""Losses (paper section 4.4): multi-positive supervised contrastive + transformation loss.

L = L_c + beta * L_Rt. L_c is the multi-positive InfoNCE of Eq. 8 on S clamped
to [-1, 1] and divided by tau (the official code's form, with its index mix-up
fixed: numerator and positive count both run over the same axis). L_Rt is
Eq. 10 with a flip-aware rotation term: ||R_pred^T R_gt - I||_F is taken as the
smaller of the two equivalent ground truths R_gt and R_gt F.
"""

from __future__ import annotations

import torch

FLIP = (1.0, -1.0, -1.0)  # tracking_zoo.conventions.GRIPPER_FLIP as a diagonal


def contrastive_loss(S: torch.Tensor, labels: torch.Tensor, valid: torch.Tensor | None = None, tau: float = 0.1) -> torch.Tensor:
    """Multi-positive InfoNCE averaged over rows that have at least one positive.

    S (B, N, M) scores; labels (B, N, M) bool positives; valid (B, N, M) bool
    entries that take part in the softmax (default all). Returns a scalar (0 if no row counts).
    """
    if valid is None:
        valid = torch.ones_like(labels)
    s = S.clamp(-1.0, 1.0) / tau
    s = s.masked_fill(~valid, float("-inf"))
    logz = torch.logsumexp(s, dim=-1, keepdim=True)
    pos = labels & valid
    npos = pos.sum(-1)
    row_loss = torch.where(pos, logz - s, torch.zeros_like(s)).sum(-1) / npos.clamp(min=1)
    rows = npos > 0
    if not rows.any():
        return S.sum() * 0.0
    return row_loss[rows].mean()


def rotation_angle(R_pred: torch.Tensor, R_gt: torch.Tensor) -> torch.Tensor:
    """Flip-aware geodesic angle (rad) per pair: (..., 3, 3) x2 -> (...), the smaller over R_gt and R_gt F."""
    M = R_pred.transpose(-1, -2) @ R_gt
    tr = torch.maximum(M.diagonal(dim1=-2, dim2=-1).sum(-1), M[..., 0, 0] - M[..., 1, 1] - M[..., 2, 2])
    return torch.arccos(((tr - 1) / 2).clamp(-1, 1))


def rotation_loss(R_pred: torch.Tensor, R_gt: torch.Tensor) -> torch.Tensor:
    """Flip-aware ||R_pred^T R_gt - I||_F per pair: (..., 3, 3) x2 -> (...)."""
    eye = torch.eye(3, dtype=R_pred.dtype, device=R_pred.device)
    flip = torch.tensor(FLIP, dtype=R_pred.dtype, device=R_pred.device)
    M = R_pred.transpose(-1, -2) @ R_gt
    a = (M - eye).flatten(-2).norm(dim=-1)
    b = (M * flip - eye).flatten(-2).norm(dim=-1)  # R_pred^T R_gt F: columns 1, 2 negated
    return torch.minimum(a, b)


def transformation_loss(
    R_pred: torch.Tensor, t_pred: torch.Tensor, R_gt: torch.Tensor, t_gt: torch.Tensor, mask: torch.Tensor | None = None
) -> torch.Tensor:
    """Eq. 10: mean flip-aware rotation term + mean translation distance (m) over masked entries.

    R (..., 3, 3), t (..., 3), mask (...) bool. Returns a scalar (0 when nothing is masked in).
    """
    r = rotation_loss(R_pred, R_gt)
    d = (t_pred - t_gt).norm(dim=-1)
    if mask is None:
        mask = torch.ones_like(d, dtype=torch.bool)
    if not mask.any():
        return R_pred.sum() * 0.0
    return r[mask].mean() + d[mask].mean()
