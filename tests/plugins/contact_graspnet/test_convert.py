"""The one Contact-GraspNet <-> graspnet-layout conversion, on hand-made grasps, both ways."""

from __future__ import annotations

import numpy as np

from tracking_zoo.conventions import MAX_GRASP_WIDTH, PANDA_CONTACT_DEPTH, PANDA_MAX_WIDTH, PANDA_TIP_DEPTH
from tracking_zoo.gripper import finger_contact_points
from tracking_zoo.objects.contacts import WIDTH_MARGIN
from tz_contact_graspnet.convert import ContactGrasps, from_graspnet, from_network, hand_poses, to_graspnet


def _top_down() -> ContactGrasps:
    """A grasp from above (approach -z) of a 4 cm thick object whose left face is at x = 0.1, z = 0.05."""
    return ContactGrasps(contacts=np.array([[0.1, 0.0, 0.05]]), approach=np.array([[0.0, 0.0, -1.0]]),
                         baseline=np.array([[1.0, 0.0, 0.0]]), widths=np.array([0.04]), scores=np.array([0.9]))


def test_top_down_grasp_in_the_graspnet_layout():
    g = to_graspnet(_top_down())
    R = g.rotation_matrices[0]
    np.testing.assert_allclose(R[:, 0], [0, 0, -1])  # approach
    np.testing.assert_allclose(R[:, 1], [1, 0, 0])  # closing
    np.testing.assert_allclose(R[:, 2], [0, -1, 0])  # approach x closing
    np.testing.assert_allclose(g.translations[0], [0.12, 0.0, 0.05])  # the middle of the two contacts
    np.testing.assert_allclose(g.widths, [0.04 + WIDTH_MARGIN])
    np.testing.assert_allclose(g.depths, [PANDA_TIP_DEPTH - PANDA_CONTACT_DEPTH])
    assert g.scores[0] == 0.9 and np.isclose(np.linalg.det(R), 1.0)
    # the fingers' pads sit around the contacts, WIDTH_MARGIN / 2 outside each
    pads = finger_contact_points(g)[0]
    np.testing.assert_allclose(pads[:, 0], [0.1 - WIDTH_MARGIN / 2, 0.14 + WIDTH_MARGIN / 2])


def test_hand_pose_is_the_packages_layout():
    T = hand_poses(_top_down())[0]
    # the Panda's base lies PANDA_CONTACT_DEPTH behind the contacts' middle, against the approach
    np.testing.assert_allclose(T[:3, 3], [0.12, 0.0, 0.05 + PANDA_CONTACT_DEPTH])
    np.testing.assert_allclose(T[:3, 2], [0, 0, -1])
    np.testing.assert_allclose(T[:3, 0], [1, 0, 0])


def test_round_trip_both_ways():
    rng = np.random.default_rng(0)
    n = 50
    a = rng.normal(size=(n, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(a, rng.normal(size=(n, 3)))
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    cg = ContactGrasps(rng.uniform(-0.3, 0.3, (n, 3)), a, b, rng.uniform(0.0, PANDA_MAX_WIDTH - WIDTH_MARGIN, n),
                       rng.uniform(0, 1, n))
    back = from_graspnet(to_graspnet(cg))
    for name in ("contacts", "approach", "baseline", "widths", "scores"):
        np.testing.assert_allclose(getattr(back, name), getattr(cg, name), atol=1e-12)
    g = to_graspnet(cg)
    again = to_graspnet(from_graspnet(g))
    np.testing.assert_allclose(again.array, g.array, atol=1e-12)


def test_width_is_capped_at_the_pandas_opening():
    wide = ContactGrasps(np.zeros((2, 3)), np.array([[0, 0, -1.0]] * 2), np.array([[1.0, 0, 0]] * 2),
                         np.array([0.079, 0.2]), np.ones(2))
    g = to_graspnet(wide)
    np.testing.assert_allclose(g.widths, [PANDA_MAX_WIDTH, PANDA_MAX_WIDTH])
    assert PANDA_MAX_WIDTH <= MAX_GRASP_WIDTH
    # the contact stays where it was for a width within the Panda's range; beyond, at the capped one
    np.testing.assert_allclose(g.translations[:, 0], [0.079 / 2, PANDA_MAX_WIDTH / 2])


def test_signed_network_width_turns_the_baseline():
    # the width head says -0.03: the object lies 3 cm along -b from the contact
    g = from_network(np.array([[0.1, 0.0, 0.05]]), np.array([[0.0, 0.0, -1.0]]), np.array([[1.0, 0.0, 0.0]]),
                     np.array([-0.03]), np.array([0.8]))
    np.testing.assert_allclose(g.baseline, [[-1.0, 0.0, 0.0]])
    np.testing.assert_allclose(g.widths, [0.03])
    np.testing.assert_allclose(to_graspnet(g).translations, [[0.085, 0.0, 0.05]])  # c + w/2 b, as the package
    wide = from_network(np.zeros((2, 3)), np.array([[0, 0, -1.0]] * 2), np.array([[1.0, 0, 0]] * 2),
                        np.array([0.2, -0.2]), np.ones(2))
    np.testing.assert_allclose(wide.widths, [PANDA_MAX_WIDTH, PANDA_MAX_WIDTH])


def test_float32_network_axes_give_orthonormal_rotations():
    # the network's approach and baseline are unit vectors orthogonal only to float32 precision
    rng = np.random.default_rng(0)
    a = rng.normal(size=(256, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(a, rng.normal(size=(256, 3)))
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    b = (b + 3e-4 * a).astype(np.float32)  # 3e-4 off orthogonal, as seen from the shipped weights
    cg = ContactGrasps(contacts=rng.normal(size=(256, 3)) * 0.1, approach=a.astype(np.float32), baseline=b,
                       widths=np.full(256, 0.04), scores=np.ones(256))
    R = to_graspnet(cg).rotation_matrices  # GraspGroup refuses rotations more than 1e-4 off orthonormal
    assert np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max() < 1e-9
    np.testing.assert_allclose(R[:, :, 0], a, atol=1e-6)  # the approach is kept
