"""Contact-GraspNet grasps <-> the project's graspnet layout (the one conversion; constants in
:mod:`tracking_zoo.conventions`).

A Contact-GraspNet grasp is a contact point c on the object, a unit approach a, a unit baseline b
(the closing line, from c towards the other finger) and a width w (the contact distance). Its
Panda hand pose has columns (b, a x b, a) and origin ``c + w/2 b - PANDA_CONTACT_DEPTH a``.
In the graspnet layout the same grasp is

* R = [a, b, a x b] (approach, closing, height),
* t = c + w/2 b, the middle of the closing line, on the finger pads' centre line,
* depth = PANDA_TIP_DEPTH - PANDA_CONTACT_DEPTH (the tips lie that far beyond t),
* width = min(w + margin, PANDA_MAX_WIDTH), height = GRIPPER_HEIGHT; margin is the clearance
  added to the contact distance (WIDTH_MARGIN by default, the detector's ``width_margin``).

The way back inverts it (with the same margin); it is exact while w + margin <= PANDA_MAX_WIDTH.

The network's width head is signed (:func:`from_network`): the object lies on the -b side of
the contact when it is negative, and the package builds its hand pose with that signed value
(``c + w/2 b``); a grasp here always has w >= 0, its baseline turned round instead.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracking_zoo.conventions import GRIPPER_HEIGHT, PANDA_CONTACT_DEPTH, PANDA_MAX_WIDTH, PANDA_TIP_DEPTH
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.objects.contacts import WIDTH_MARGIN

#: graspnet-layout depth of every converted grasp (m).
DEPTH = PANDA_TIP_DEPTH - PANDA_CONTACT_DEPTH


@dataclass(frozen=True)
class ContactGrasps:
    """Contact-GraspNet grasps: contacts (n, 3), approach (n, 3), baseline (n, 3) unit vectors,
    widths (n,) contact distances (m), scores (n,)."""

    contacts: np.ndarray
    approach: np.ndarray
    baseline: np.ndarray
    widths: np.ndarray
    scores: np.ndarray


def from_network(points: np.ndarray, approach: np.ndarray, baseline: np.ndarray, width: np.ndarray,
                 scores: np.ndarray) -> ContactGrasps:
    """Grasps from the network's outputs at its samples (n, 3), (n, 3), (n, 3), signed width (n,),
    scores (n,): baseline * sign(width), |width| capped at PANDA_MAX_WIDTH."""
    w = np.asarray(width, np.float64)
    sign = np.where(w < 0, -1.0, 1.0)
    return ContactGrasps(np.asarray(points, np.float64), np.asarray(approach, np.float64),
                         np.asarray(baseline, np.float64) * sign[:, None], np.minimum(np.abs(w), PANDA_MAX_WIDTH),
                         np.asarray(scores, np.float64))


def to_graspnet(g: ContactGrasps, margin: float = WIDTH_MARGIN) -> GraspGroup:
    """The graspnet-layout GraspGroup of the same grasps (module docstring), in the same order."""
    a = np.asarray(g.approach, np.float64)
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    # The network's two unit vectors are orthogonal only to float32 precision (up to ~3e-4 seen):
    # the baseline is made exactly orthogonal to the approach (Gram-Schmidt), the approach kept.
    b = np.asarray(g.baseline, np.float64)
    b = b - np.sum(a * b, axis=-1, keepdims=True) * a
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    w = np.clip(np.asarray(g.widths, np.float64), 0.0, PANDA_MAX_WIDTH)
    R = np.stack([a, b, np.cross(a, b)], axis=-1)
    t = np.asarray(g.contacts, np.float64) + w[:, None] / 2 * b
    return GraspGroup.from_parts(R, t, scores=g.scores, widths=np.minimum(w + margin, PANDA_MAX_WIDTH),
                                 heights=GRIPPER_HEIGHT, depths=DEPTH)


def from_graspnet(grasps: GraspGroup, margin: float = WIDTH_MARGIN) -> ContactGrasps:
    """The Contact-GraspNet grasps of a graspnet-layout group (the inverse of :func:`to_graspnet`)."""
    R = grasps.rotation_matrices
    a, b = R[:, :, 0], R[:, :, 1]
    w = np.clip(grasps.widths - margin, 0.0, PANDA_MAX_WIDTH)
    return ContactGrasps(grasps.translations - w[:, None] / 2 * b, a, b, w, grasps.scores.copy())


def hand_poses(g: ContactGrasps) -> np.ndarray:
    """(n, 4, 4) Panda hand poses as cgn-pytorch builds them (columns b, a x b, a; origin at the hand's base)."""
    a = np.asarray(g.approach, np.float64)
    b = np.asarray(g.baseline, np.float64)
    T = np.tile(np.eye(4), (len(a), 1, 1))
    T[:, :3, 0], T[:, :3, 1], T[:, :3, 2] = b, np.cross(a, b), a
    T[:, :3, 3] = g.contacts + np.asarray(g.widths)[:, None] / 2 * b - PANDA_CONTACT_DEPTH * a
    return T
