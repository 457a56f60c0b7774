"""The parallel-jaw gripper model shared by labels, detectors, collision checks and metrics.

In the grasp frame (see :mod:`tracking_zoo.conventions`) the two fingers are
boxes ``d - FINGER_LENGTH < x < d``, ``w/2 < |y| < w/2 + FINGER_WIDTH``,
``|z| < h/2``; the base (palm) spans ``d - FINGER_LENGTH - FINGER_WIDTH < x <=
d - FINGER_LENGTH`` across the whole width; the *closing region* is the volume
the fingers sweep when they close: ``d - FINGER_LENGTH < x < d``, ``|y| < w/2``,
``|z| < h/2``.
"""

from __future__ import annotations

import numpy as np

from .conventions import FINGER_LENGTH, FINGER_WIDTH
from .grasps import GraspGroup


def points_in_grasp_frames(points: np.ndarray, grasps: GraspGroup) -> np.ndarray:
    """Express points (N, 3) in each grasp's frame: (M, N, 3), p' = R^T (p - t)."""
    R = grasps.rotation_matrices
    t = grasps.translations
    return np.einsum("mji,mnj->mni", R, points[None, :, :] - t[:, None, :])


def closing_region_mask(points: np.ndarray, grasps: GraspGroup) -> np.ndarray:
    """(M, N) bool: which points lie in each grasp's closing region."""
    local = points_in_grasp_frames(points, grasps)
    d = grasps.depths[:, None]
    w = grasps.widths[:, None]
    h = grasps.heights[:, None]
    x, y, z = local[..., 0], local[..., 1], local[..., 2]
    return (x > d - FINGER_LENGTH) & (x < d) & (np.abs(y) < w / 2) & (np.abs(z) < h / 2)


def finger_contact_points(grasps: GraspGroup) -> np.ndarray:
    """Nominal finger-pad centres (M, 2, 3) at the open width, at the grasp centre's depth."""
    R = grasps.rotation_matrices
    t = grasps.translations
    half = (grasps.widths / 2)[:, None] * R[:, :, 1]
    return np.stack([t - half, t + half], axis=1)


__all__ = ["FINGER_LENGTH", "FINGER_WIDTH", "closing_region_mask", "finger_contact_points", "points_in_grasp_frames"]
