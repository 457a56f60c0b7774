"""Hand-built table scenes for the tests: objects at world poses, a camera, a rendered cloud."""

from __future__ import annotations

import numpy as np

from tracking_zoo.geometry import invert_pose, make_pose
from tracking_zoo.objects.library import make_procedural
from tracking_zoo.objects.render import intrinsics, look_at, render_cloud

K = intrinsics(320, 180, 70.0)
SIZE = (320, 180)


def two_objects():
    """A box and a cylinder (ObjectModels)."""
    box = make_procedural("box", {"sx": 0.04, "sy": 0.06, "sz": 0.03}, "box_s", texture_seed=1)
    cyl = make_procedural("cylinder", {"r": 0.025, "h": 0.08}, "cyl_s", texture_seed=2)
    return [box, cyl]


def table_scene(gap: float = 0.12, yaw: float = 0.3, eye=(0.0, -0.35, 0.35), num_points: int = 8000):
    """(objects, world poses, camera pose, camera-frame poses dict, points, ids) of the two objects on a table."""
    from scipy.spatial.transform import Rotation

    objs = two_objects()
    poses = [
        make_pose(Rotation.from_euler("z", yaw).as_matrix(), [-gap / 2, 0.0, 0.0]),
        make_pose(np.eye(3), [gap / 2, 0.0, 0.0]),
    ]
    cam = look_at(np.asarray(eye, dtype=np.float64), np.array([0.0, 0.0, 0.03]))
    pts, _, ids = render_cloud(objs, poses, cam, K, size=SIZE, num_points=num_points)
    cam_poses = {i + 1: invert_pose(cam) @ T for i, T in enumerate(poses)}
    return objs, poses, cam, cam_poses, pts, ids
