"""Small numeric helpers tuned for large point arrays."""

from __future__ import annotations

import numpy as np


def apply_pose(T: np.ndarray, p: np.ndarray) -> np.ndarray:
    """T (4, 4) applied to points (N, 3) -> (N, 3) float64.

    Same result as :func:`tracking_zoo.geometry.transform_points`; written as three broadcast
    products because numpy's matmul with a 3-wide inner dimension is several times slower
    on large N.
    """
    p = np.asarray(p, dtype=np.float64)
    R = np.asarray(T, dtype=np.float64)[:3, :3]
    return p[:, 0:1] * R[:, 0] + p[:, 1:2] * R[:, 1] + p[:, 2:3] * R[:, 2] + T[:3, 3]
