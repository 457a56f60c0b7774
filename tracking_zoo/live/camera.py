"""A camera pose for a cloud that comes without one, from the table it looks at.

Plugins read ``Frame.camera_pose`` (world-from-camera, world z up, the table top at z = 0):
``gnn`` drops grasps approaching from below, ``pose6d`` keeps the table plane. A user's cloud
rarely carries that pose, so it is estimated: the dominant plane of the cloud is the table, its
normal (towards the camera) is world z, the camera's foot on the plane is the world origin and
world x is the camera's x axis laid onto the plane.
"""

from __future__ import annotations

import numpy as np

from ..geometry import make_pose
from ..threads import set_open3d_threads

#: Points used for the plane fit, its inlier distance (m) and the share of points it must hold.
PLANE_SAMPLES = 5000
PLANE_DIST = 0.005
PLANE_MIN_SHARE = 0.15


def fit_table_plane(points: np.ndarray, seed: int = 0) -> np.ndarray | None:
    """The dominant plane (a, b, c, d) of ``points`` (N, 3), unit normal, the origin on its positive
    side (a p + d > 0 at the camera); None when it holds less than PLANE_MIN_SHARE of the points."""
    import open3d as o3d

    pts = np.asarray(points, dtype=np.float64)
    if len(pts) < 3:
        return None
    rng = np.random.default_rng(seed)
    sub = pts[rng.choice(len(pts), size=min(len(pts), PLANE_SAMPLES), replace=False)]
    set_open3d_threads(1)  # seeded RANSAC is reproducible on one thread only
    o3d.utility.random.seed(seed)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(sub))
    model, inliers = pcd.segment_plane(distance_threshold=PLANE_DIST, ransac_n=3, num_iterations=200)
    if len(inliers) < PLANE_MIN_SHARE * len(sub):
        return None
    plane = np.asarray(model, dtype=np.float64)
    plane /= np.linalg.norm(plane[:3])
    return -plane if plane[3] < 0 else plane


def table_camera_pose(points: np.ndarray, seed: int = 0) -> np.ndarray:
    """World-from-camera pose (4, 4) for a camera-frame cloud (N, 3) of a table-top scene.

    Without a dominant plane the camera is taken as level: world z is the image's up (-y), the
    world origin the camera centre.
    """
    plane = fit_table_plane(points, seed)
    if plane is None:
        z, origin = np.array([0.0, -1.0, 0.0]), np.zeros(3)
    else:
        z, origin = plane[:3], -plane[3] * plane[:3]  # the camera centre's foot on the plane
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    if np.linalg.norm(x) < 1e-6:  # camera x along the normal: use its y instead
        x = np.array([0.0, 1.0, 0.0]) - z[1] * z
    x /= np.linalg.norm(x)
    R_cw = np.stack([x, np.cross(z, x), z], axis=1)  # world axes in camera coordinates
    return make_pose(R_cw.T, -R_cw.T @ origin)
