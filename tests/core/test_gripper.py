"""The gripper model: centring a grasp on the points between its fingers."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from tracking_zoo.gripper import centred_on_points, closing_region_mask
from tracking_zoo.grasps import GraspGroup


def top_down(centre, width=0.06, depth=0.03) -> GraspGroup:
    """A grasp approaching straight down (-z world) onto ``centre``, closing along world x."""
    R = np.stack([[0, 0, -1], [1, 0, 0], [0, -1, 0]], axis=1).astype(float)  # columns: approach, closing, third
    return GraspGroup.from_parts(R[None], np.asarray(centre, dtype=float)[None], widths=width, depths=depth)


@pytest.fixture
def cylinder_top() -> np.ndarray:
    """Surface points of a standing cylinder (radius 2 cm, 8 cm tall) centred at the origin's axis."""
    mesh = trimesh.creation.cylinder(radius=0.02, height=0.08)
    mesh.apply_translation([0, 0, 0.04])
    points, _ = trimesh.sample.sample_surface_even(mesh, 4000, seed=0)
    return points


def test_an_off_centre_grasp_moves_onto_the_cylinder_axis(cylinder_top):
    off = top_down([0.004, 0.014, 0.07])  # 4 mm off along closing, 14 mm along the pads
    assert closing_region_mask(cylinder_top, off)[0].sum() > 0
    centred = centred_on_points(cylinder_top, off)
    assert np.allclose(centred.translations[0][:2], 0.0, atol=2e-3)
    assert centred.translations[0][2] == pytest.approx(0.07)  # not moved along the approach
    assert np.allclose(centred.rotation_matrices, off.rotation_matrices)
    assert centred.widths[0] == off.widths[0] and centred.depths[0] == off.depths[0]


def test_a_grasp_with_nothing_between_its_fingers_is_kept(cylinder_top):
    far = top_down([0.2, 0.0, 0.07])
    assert np.array_equal(centred_on_points(cylinder_top, far).array, far.array)


def test_along_a_long_object_only_the_closing_axis_moves():
    bar = trimesh.creation.box(extents=[0.03, 0.30, 0.03])  # long along world y = the grasp's third axis
    bar.apply_translation([0, 0, 0.015])
    points, _ = trimesh.sample.sample_surface_even(bar, 6000, seed=0)
    g = top_down([0.005, 0.05, 0.02])
    centred = centred_on_points(points, g)
    assert centred.translations[0][0] == pytest.approx(0.0, abs=2e-3)  # centred between the fingers
    assert centred.translations[0][1] == pytest.approx(0.05, abs=3e-3)  # the bar goes on beyond the reach both ways
