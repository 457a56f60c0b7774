"""graspnet-baseline's model-free collision detector, on a voxelised scene cloud.

Scene points are moved into each grasp frame ((p - t) R); a grasp collides when
the points inside its fingers, base and the approach clearance behind the base,
divided by those parts' volume in voxels, exceed ``collision_thresh``. The
grasp-frame coordinates come from three (N, 3) x (3, m) products per chunk of
grasps, so the official dense M x N x 3 array never exists.
"""

from __future__ import annotations

import numpy as np

from tracking_zoo.conventions import FINGER_LENGTH, FINGER_WIDTH
from tracking_zoo.grasps import GraspGroup

_CHUNK_ELEMS = 1 << 22


def voxel_downsample(points: np.ndarray, voxel_size: float) -> np.ndarray:
    """(N, 3) -> (N', 3) float64: open3d's voxel down-sampling (mean per voxel)."""
    import open3d as o3d

    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, np.float64)))
    return np.asarray(cloud.voxel_down_sample(voxel_size).points)


def collision_mask(
    points: np.ndarray,
    grasps: GraspGroup,
    voxel_size: float = 0.01,
    approach_dist: float = 0.05,
    collision_thresh: float = 0.01,
) -> np.ndarray:
    """(M,) bool: which grasps collide with the scene cloud ``points`` (N, 3), camera frame, m."""
    m = len(grasps)
    out = np.zeros(m, bool)
    if m == 0:
        return out
    scene = voxel_downsample(points, voxel_size).astype(np.float32)
    R = grasps.rotation_matrices.astype(np.float32)
    t = grasps.translations.astype(np.float32)
    h, w, d = (a.astype(np.float32) for a in (grasps.heights, grasps.widths, grasps.depths))
    volume = (
        2 * h * FINGER_LENGTH * FINGER_WIDTH + h * (w + 2 * FINGER_WIDTH) * FINGER_WIDTH
        + h * (w + 2 * FINGER_WIDTH) * approach_dist
    ) / voxel_size**3
    step = max(1, _CHUNK_ELEMS // max(len(scene), 1))
    for s in range(0, m, step):
        sl = slice(s, s + step)
        Rc, tc = R[sl], t[sl]
        # column k of the local coordinates: p . R[:, :, k] - t . R[:, :, k] -> (N, m')
        x, y, z = (scene @ Rc[:, :, k].T - np.einsum("md,md->m", tc, Rc[:, :, k]) for k in range(3))
        hc, wc, dc = h[sl] / 2, w[sl] / 2, d[sl]
        in_h = np.abs(z) < hc
        outer = np.abs(y) < wc + FINGER_WIDTH
        base_x = dc - FINGER_LENGTH
        fingers = (x > base_x) & (x < dc) & (np.abs(y) > wc)  # left (y < -w/2) or right (y > w/2)
        behind = (x <= base_x) & (x > base_x - FINGER_WIDTH - approach_dist)  # bottom plate + clearance
        hits = (in_h & outer & (fingers | behind)).sum(axis=0)
        out[sl] = hits / (volume[sl] + 1e-6) > collision_thresh
    return out
