"""graspnet's template views and view/angle -> rotation, in torch and numpy.

Views are the Fibonacci lattice of graspnet-baseline's ``generate_grasp_views``;
the approach direction of a view is its negation. A rotation is built from an
approach vector and an in-plane angle as ``batch_viewpoint_params_to_matrix``
does: x = approach, y = (-a_y, a_x, 0) normalised (or (0, 1, 0) when that is
zero), z = x cross y, R = [x y z] Rx(angle). This matches the grasp frame of
:mod:`tracking_zoo.conventions` (columns: approach, closing, height).
"""

from __future__ import annotations

import numpy as np
import torch


def grasp_views(num_views: int = 300) -> np.ndarray:
    """(V, 3) float32 unit view directions on a Fibonacci sphere (graspnet's order)."""
    phi = (np.sqrt(5) - 1) / 2
    i = np.arange(num_views)
    z = (2 * i + 1) / num_views - 1
    r = np.sqrt(1 - z**2)
    return np.stack([r * np.cos(2 * i * np.pi * phi), r * np.sin(2 * i * np.pi * phi), z], 1).astype(np.float32)


def viewpoint_to_matrix(towards: torch.Tensor, angle: torch.Tensor) -> torch.Tensor:
    """Approach vectors (N, 3) and in-plane angles (N,) rad -> rotations (N, 3, 3)."""
    x = towards
    zeros = torch.zeros_like(x[:, 0])
    y = torch.stack([-x[:, 1], x[:, 0], zeros], dim=-1)
    degenerate = torch.linalg.norm(y, dim=-1) == 0
    y = torch.where(degenerate[:, None], torch.tensor([0.0, 1.0, 0.0], dtype=x.dtype, device=x.device), y)
    x = x / torch.linalg.norm(x, dim=-1, keepdim=True)
    y = y / torch.linalg.norm(y, dim=-1, keepdim=True)
    z = torch.cross(x, y, dim=-1)
    s, c = torch.sin(angle), torch.cos(angle)
    one, zero = torch.ones_like(s), torch.zeros_like(s)
    rx = torch.stack([one, zero, zero, zero, c, -s, zero, s, c], dim=-1).reshape(-1, 3, 3)
    return torch.stack([x, y, z], dim=-1) @ rx


def viewpoint_to_matrix_np(towards: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """numpy form of :func:`viewpoint_to_matrix`: (N, 3), (N,) -> (N, 3, 3) float64."""
    t = torch.from_numpy(np.asarray(towards, np.float64).reshape(-1, 3))
    a = torch.from_numpy(np.broadcast_to(np.asarray(angle, np.float64), (len(t),)).copy())
    return viewpoint_to_matrix(t, a).numpy()
