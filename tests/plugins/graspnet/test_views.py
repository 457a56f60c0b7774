"""Template views and rotations agree with the objects' annotation lattice (same conventions)."""

from __future__ import annotations

import numpy as np

from tracking_zoo.objects.annotation import fibonacci_views, view_angle_rotations
from tz_graspnet.views import grasp_views, viewpoint_to_matrix_np


def test_views_and_rotations_match_the_annotation_lattice() -> None:
    v = grasp_views(300)
    np.testing.assert_allclose(v, fibonacci_views(300), atol=1e-6)
    angles = np.arange(12) * np.pi / 12
    mine = viewpoint_to_matrix_np(np.repeat(-v, 12, 0), np.tile(angles, 300)).reshape(300, 12, 3, 3)
    np.testing.assert_allclose(mine, view_angle_rotations(-v, angles), atol=1e-6)
    # columns: approach = -view, right-handed
    np.testing.assert_allclose(mine[:, 0, :, 0], -v, atol=1e-6)
    np.testing.assert_allclose(np.linalg.det(mine.reshape(-1, 3, 3)), 1.0, atol=1e-6)


def test_vertical_approach_falls_back_to_y_axis() -> None:
    R = viewpoint_to_matrix_np(np.array([[0.0, 0.0, 1.0]]), np.zeros(1))[0]
    np.testing.assert_allclose(R[:, 1], [0.0, 1.0, 0.0], atol=1e-9)
