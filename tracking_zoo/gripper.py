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


def _in_closing_region(local: np.ndarray, depth, width, half_height) -> np.ndarray:
    """Which points (..., 3), in a grasp's frame, lie in its closing region with ``|z| < half_height``."""
    x, y, z = local[..., 0], local[..., 1], local[..., 2]
    return (x > depth - FINGER_LENGTH) & (x < depth) & (np.abs(y) < width / 2) & (np.abs(z) < half_height)


def closing_region_mask(points: np.ndarray, grasps: GraspGroup) -> np.ndarray:
    """(M, N) bool: which points lie in each grasp's closing region."""
    local = points_in_grasp_frames(points, grasps)
    return _in_closing_region(local, grasps.depths[:, None], grasps.widths[:, None], grasps.heights[:, None] / 2)


def centred_on_points(points: np.ndarray, grasp: GraspGroup, reach: float = 0.03, min_points: int = 10,
                      passes: int = 3) -> GraspGroup:
    """``grasp`` (one row) moved along its third (z) and closing (y) axes to the middle of the
    ``points`` (N, 3, the grasp's frame of reference) that its fingers would close on.

    The points taken are those of the closing region widened to ``|z| < reach`` (m): along z the
    grasp moves to the middle of their extent, then along y to the middle of the extent of those
    now between the pads (``|z| < h/2``); ``passes`` rounds, so that an object the widened region
    cuts is centred too. Orientation, width and depth are kept. Where the region holds fewer than
    ``min_points`` points the grasp stays where it is. Returns a new one-row group.
    """
    points = np.asarray(points, dtype=np.float64)
    g = grasp[0]
    d, w, h = float(g.depths[0]), float(g.widths[0]), float(g.heights[0])
    for _ in range(passes):
        local = points_in_grasp_frames(points, g)[0]
        y, z = local[:, 1], local[:, 2]
        near = _in_closing_region(local, d, w, reach)
        if near.sum() < min_points:
            break
        dz = 0.5 * (z[near].min() + z[near].max())
        between = near & (np.abs(z - dz) < h / 2)
        dy = 0.5 * (y[between].min() + y[between].max()) if between.sum() >= min_points else 0.0
        pose = g.poses[0].copy()
        pose[:3, 3] += pose[:3, 1] * dy + pose[:3, 2] * dz
        g = g.with_poses(pose[None])
    return g


def finger_contact_points(grasps: GraspGroup) -> np.ndarray:
    """Nominal finger-pad centres (M, 2, 3) at the open width, at the grasp centre's depth."""
    R = grasps.rotation_matrices
    t = grasps.translations
    half = (grasps.widths / 2)[:, None] * R[:, :, 1]
    return np.stack([t - half, t + half], axis=1)


__all__ = ["FINGER_LENGTH", "FINGER_WIDTH", "centred_on_points", "closing_region_mask", "finger_contact_points", "points_in_grasp_frames"]
