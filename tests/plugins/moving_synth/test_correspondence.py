"""Correspondence labels on a hand-made case."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from tracking_zoo.geometry import make_pose
from tracking_zoo.grasps import GraspGroup


def _grasp(R, t):
    return GraspGroup.from_parts(np.asarray(R)[None], np.asarray(t)[None])


def test_labels_hand_made():
    from tz_moving_synth.correspondence import correspondence_labels

    # object 1 at the origin in frame a; moved and turned 90 deg about z in frame b
    Pa = {1: np.eye(4), 2: make_pose(np.eye(3), [0.3, 0, 0])}
    move = make_pose(Rotation.from_euler("z", 90, degrees=True).as_matrix(), [0.1, 0.2, 0.0])
    Pb = {1: move, 2: Pa[2]}
    base_R = np.eye(3)
    a = _grasp(base_R, [0.0, 0.0, 0.05])

    def in_b(R_obj, t_obj):  # a grasp given in object 1's frame, seen in frame b
        return _grasp(move[:3, :3] @ R_obj, move[:3, :3] @ np.asarray(t_obj) + move[:3, 3])

    rz = lambda deg: Rotation.from_euler("x", deg, degrees=True).as_matrix()  # about the approach axis
    b = GraspGroup.concat([
        in_b(base_R, [0, 0, 0.05]),           # same grasp, moved with the object
        in_b(base_R, [0.02, 0, 0.05]),         # 2 cm off in the object frame
        in_b(base_R, [0.04, 0, 0.05]),         # 4 cm off
        in_b(rz(40), [0, 0, 0.05]),            # 40 deg
        in_b(rz(50), [0, 0, 0.05]),            # 50 deg
        in_b(rz(180), [0, 0, 0.05]),           # the flipped gripper: the same grasp
        _grasp(base_R, [0.0, 0.0, 0.05]),      # where it was in frame a, but the object moved
    ])
    ids_b = np.array([1, 1, 1, 1, 1, 1, 1])
    labels = correspondence_labels(a, np.array([1]), Pa, b, ids_b, Pb)
    assert labels[0].tolist() == [True, True, False, True, False, True, False]
    # another object, or the table, never corresponds
    assert not correspondence_labels(a, np.array([1]), Pa, b[:1], np.array([2]), Pb).any()
    assert not correspondence_labels(a, np.array([0]), Pa, b[:1], np.array([0]), Pb).any()


def test_object_ids_of_detected_grasps():
    from tz_moving_synth.correspondence import grasp_object_ids

    points = np.array([[0, 0, 0.5], [0.1, 0, 0.5], [0.2, 0, 0.5]])
    ids = np.array([0, 3, 4])
    g = GraspGroup.from_parts(np.tile(np.eye(3), (2, 1, 1)), [[0.11, 0, 0.5], [0.19, 0.01, 0.5]])
    assert grasp_object_ids(g, points, ids).tolist() == [3, 4]


def test_labels_on_a_generated_sequence(tiny_split):
    """Reference grasps moved by the ground truth correspond to themselves between any two frames."""
    from tz_moving_synth.correspondence import frame_labels

    _, _, seqs, _ = tiny_split
    seq = seqs[0]
    truth = seq.truth()
    frames = list(seq.frames())
    a, b = truth.frames[0], truth.frames[3]
    lab = frame_labels(a, b, a.targets, frames[0].points, b.targets, frames[3].points)
    assert lab.shape == (10, 10)
    # the diagonal holds wherever the nearest observed point of both grasps is on the right object
    from tz_moving_synth.correspondence import grasp_object_ids

    ida = grasp_object_ids(a.targets, frames[0].points, a.point_object_ids)
    idb = grasp_object_ids(b.targets, frames[3].points, b.point_object_ids)
    ids_ok = (ida == a.targets.object_ids) & (idb == b.targets.object_ids)
    assert ids_ok.sum() >= 5
    assert np.all(np.diag(lab)[ids_ok])
    # two references on different objects never correspond
    other = a.targets.object_ids[:, None] != b.targets.object_ids[None, :]
    assert not lab[other].any()
