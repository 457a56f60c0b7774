"""The contact, antipodal and collision tests on hand-made cases."""

from __future__ import annotations

import numpy as np
import pytest

from tracking_zoo.conventions import FINGER_LENGTH, FINGER_WIDTH
from tracking_zoo.objects.contacts import (
    body_rays_collide,
    closing_contacts,
    friction_score,
    gripper_points_mask,
    points_collide,
    raycasting_scene,
    table_collides,
)
from tracking_zoo.objects.annotation import collision_points

from .conftest import BOX

CENTRE = np.array([0.0, 0.0, BOX[2] / 2])


@pytest.fixture(scope="module")
def scene(box):
    return raycasting_scene([box.mesh])


@pytest.mark.parametrize("axis", [0, 1])
def test_box_contact_width_equals_its_extent(scene, axis):
    y = np.eye(3)[axis]
    offsets = np.array([[0, 0, 0], [0.005, 0.004, 0.003], [-0.01, 0.012, -0.004]]) * (1 - np.eye(3)[axis])
    con = closing_contacts(scene, CENTRE + offsets, np.tile(y, (3, 1)), 0.1)
    assert con.valid.all()
    assert np.allclose(con.width, BOX[axis], atol=1e-5)
    assert np.allclose(con.mu, 0, atol=1e-3)
    assert np.all(friction_score(con.mu) == 0.2)
    assert np.allclose(con.points[:, 1, axis] - con.points[:, 0, axis], BOX[axis], atol=1e-5)


def test_oblique_closing_needs_friction_tan_of_the_angle(scene):
    for deg, expected in [(10, 0.2), (20, 0.4), (30, 0.6), (45, 1.0), (55, -1.0)]:
        a = np.deg2rad(deg)
        y = np.array([np.cos(a), np.sin(a), 0.0])  # tilted in the x-y plane: contacts on the x faces
        con = closing_contacts(scene, CENTRE[None], y[None], 0.1)
        assert con.valid[0]
        assert con.mu[0] == pytest.approx(np.tan(a), rel=1e-3)
        assert friction_score(con.mu)[0] == pytest.approx(expected)


def test_opening_smaller_than_the_object_starts_inside(scene):
    con = closing_contacts(scene, CENTRE[None], np.array([[0.0, 1.0, 0.0]]), BOX[1] - 0.01)
    assert con.inside[0] and not con.valid[0]


def test_line_missing_the_object_is_empty(scene):
    con = closing_contacts(scene, np.array([[0.0, 0.0, 0.2]]), np.array([[1.0, 0.0, 0.0]]), 0.1)
    assert not con.valid[0] and not con.inside[0] and np.isinf(con.mu[0])


def test_friction_score_thresholds():
    got = friction_score(np.array([0.0, 0.2, 0.21, 0.4, 1.19, 1.2, 1.3, np.inf]))
    assert got.tolist() == pytest.approx([0.2, 0.2, 0.4, 0.4, 1.2, 1.2, -1, -1])


def test_gripper_points_mask_geometry():
    w, d = 0.06, 0.02
    pts = np.array([
        [0.0, 0.0, 0.0],                          # between the fingers
        [0.0, w / 2 + FINGER_WIDTH / 2, 0.0],     # inside the right finger
        [0.0, -w / 2 - FINGER_WIDTH / 2, 0.0],    # inside the left finger
        [d - FINGER_LENGTH - 0.005, 0.0, 0.0],    # inside the base
        [d - FINGER_LENGTH - 0.04, 0.0, 0.0],     # inside the approach column
        [d - FINGER_LENGTH - 0.07, 0.0, 0.0],     # behind the approach column
        [0.0, w / 2 + FINGER_WIDTH / 2, 0.02],    # above the finger (|z| > h/2)
        [d + 0.001, w / 2 + FINGER_WIDTH / 2, 0], # beyond the finger tips
    ])
    got = gripper_points_mask(pts[:, 0], pts[:, 1], pts[:, 2], w, d)
    assert got.tolist() == [False, True, True, True, True, False, False, False]


def _grasp(R, t):
    return np.asarray(R, dtype=np.float64)[None], np.asarray(t, dtype=np.float64)[None]


def test_top_down_grasp_around_the_box_is_free_and_one_through_it_collides(box, scene):
    R = np.stack([[0, 0, -1.0], [1.0, 0, 0], [0, -1.0, 0]], axis=1)  # columns: approach, closing, height
    assert np.isclose(np.linalg.det(R), 1)
    top = np.array([0.0, 0.0, BOX[2]])
    cpts = collision_points(box.mesh)
    # fingers open 1 cm wider than the box's x extent, reaching 2 cm down: free
    Rg, tg = _grasp(R, top)
    assert not body_rays_collide(scene, tg, Rg, BOX[0] + 0.01, 0.02)[0]
    assert not points_collide(cpts, tg, Rg, BOX[0] + 0.01, 0.02)[0]
    # the same grasp, closing along the box's long side with a too-small opening: fingers in the box
    Ry = np.stack([[0, 0, -1.0], [0, 1.0, 0], [1.0, 0, 0]], axis=1)
    Rg, _ = _grasp(Ry, top)
    assert body_rays_collide(scene, tg, Rg, BOX[0] + 0.01, 0.02)[0]
    assert points_collide(cpts, tg, Rg, BOX[0] + 0.01, 0.02)[0]
    # the free grasp moved 2 cm along its closing axis: one finger goes down through the box
    Rg, tg = _grasp(R, top + np.array([0.02, 0.0, 0.0]))
    assert body_rays_collide(scene, tg, Rg, BOX[0] + 0.01, 0.02)[0]
    assert points_collide(cpts, tg, Rg, BOX[0] + 0.01, 0.02)[0]
    # a gripper so deep that its base sits inside the box
    Rg, tg = _grasp(R, top)
    assert body_rays_collide(scene, tg, Rg, BOX[0] + 0.01, FINGER_LENGTH + 0.005)[0]
    assert points_collide(cpts, tg, Rg, BOX[0] + 0.01, FINGER_LENGTH + 0.005)[0]


def test_table_collision():
    R = np.stack([[0, 0, -1.0], [1.0, 0, 0], [0, -1.0, 0]], axis=1)
    T = np.eye(4)[None].repeat(2, 0)
    T[:, :3, :3] = R
    T[0, :3, 3] = [0, 0, 0.03]   # tips at z = 0.01: clear
    T[1, :3, 3] = [0, 0, 0.01]   # tips at z = -0.01: through the table
    assert table_collides(T, 0.05, 0.02).tolist() == [False, True]
