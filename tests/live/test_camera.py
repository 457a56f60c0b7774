"""The camera pose fitted to a table-top cloud."""

from __future__ import annotations

import numpy as np

from tracking_zoo.geometry import invert_pose, transform_points
from tracking_zoo.live.camera import table_camera_pose
from tracking_zoo.objects.render import look_at


def _scene(eye):
    """A camera-frame cloud of a 0.8 m table (z = 0) with a box on it, seen from ``eye``."""
    rng = np.random.default_rng(0)
    table = np.c_[rng.uniform(-0.4, 0.4, (4000, 2)), np.zeros(4000)]
    box = rng.uniform([-0.03, -0.03, 0.0], [0.03, 0.03, 0.1], (800, 3))
    pose = look_at(np.asarray(eye, float), np.zeros(3))
    return transform_points(invert_pose(pose), np.concatenate([table, box])), pose


def test_fitted_pose_puts_the_table_at_z0_with_z_up():
    for eye in ([0.1, -0.5, 0.6], [0.0, -0.05, 0.9], [0.6, 0.2, 0.4]):
        pts, truth = _scene(eye)
        est = table_camera_pose(pts)
        world = transform_points(est, pts)
        assert np.median(np.abs(world[:-800, 2])) < 1e-3  # the table at z = 0
        assert np.percentile(world[-800:, 2], 90) > 0.05  # the box stands up
        assert abs(est[2, 3] - eye[2]) < 5e-3  # the camera's height
        np.testing.assert_allclose(est[2, :3], truth[2, :3], atol=1e-2)  # world z in camera coordinates


def test_no_plane_gives_a_level_camera():
    pts = np.random.default_rng(1).normal(size=(3000, 3)) * 0.1 + [0, 0, 1.0]
    est = table_camera_pose(pts)
    np.testing.assert_allclose(est[2, :3], [0.0, -1.0, 0.0], atol=1e-12)  # world up = image up
