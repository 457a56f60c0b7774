"""research/scripts/gnn_twins.py: outputs on two identical boxes are counted as own, twin or elsewhere."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

import gnn_twins as twins  # research/scripts/ (conftest.py)
from tracking_zoo import Detections
from tracking_zoo.eval.metrics import any_admissible
from tracking_zoo.frames import Frame, FrameTruth, SequenceTruth
from tracking_zoo.geometry import make_pose
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.testing.scene import BOX_CENTER, INTRINSICS, box_frame, box_grasps, box_sequence

COPY = np.array([0.12, 0.0, 0.0])  # the second box, 12 cm along x from the first
FRAMES = 4


@dataclass
class TwoBoxes:
    """Two identical boxes, the second COPY from the first, still; target 0 is the first box's middle grasp."""

    name: str = "two_boxes"
    split: str = "test"
    num_frames: int = FRAMES

    @property
    def references(self) -> GraspGroup:
        return box_grasps(count=1).with_columns(object_ids=-1)

    def _cloud(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        a = box_frame(index=j, seed=j)
        n_box = len(a.points) // 3
        second = a.points[-n_box:] + COPY
        ids = np.r_[np.zeros(len(a.points) - n_box, np.int64), np.ones(n_box, np.int64), np.full(n_box, 2)]
        return np.concatenate([a.points, second]), ids

    def frames(self):
        for j in range(self.num_frames):
            pts, _ = self._cloud(j)
            yield Frame(pts, np.full((len(pts), 3), 0.5), 0.1 * j, INTRINSICS, np.eye(4), (640, 360), j)

    def truth(self) -> SequenceTruth:
        one = box_sequence("one", "test", num_frames=1).truth().objects[1]
        poses = np.stack([make_pose(np.eye(3), BOX_CENTER), make_pose(np.eye(3), BOX_CENTER + COPY)])
        frames = []
        for j in range(self.num_frames):
            _, ids = self._cloud(j)
            targets = box_grasps(count=1).with_columns(object_ids=1)
            frames.append(FrameTruth(np.array([1, 2]), poses, ids, targets, np.ones(1, bool)))
        return SequenceTruth(frames, {1: one, 2: one})


class Scripted:
    """A tracker (reset / update) that outputs target 0 at the poses it is given, one per update."""

    def __init__(self, outputs: list[GraspGroup]) -> None:
        self.outputs = outputs

    def reset(self, frame, detections, targets) -> None:
        self.j = 0

    def update(self, frame, detections) -> GraspGroup:
        out = self.outputs[self.j]
        self.j += 1
        return out.with_columns(track_ids=0)


def _turned(g: GraspGroup) -> GraspGroup:
    """g turned 90 deg about its approach axis (outside the 30 deg gate of g)."""
    turn = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])
    return g.with_poses(make_pose(g.rotation_matrices @ turn, g.translations))


def test_outputs_are_counted_by_where_they_land():
    seq = TwoBoxes()
    own, twin = box_grasps(count=1), box_grasps(COPY, count=1)
    outputs = [own, twin, _turned(twin)]
    dets = [Detections(GraspGroup.concat([own, twin]))] + [Detections(twin)] * (FRAMES - 1)
    c = twins.count_sequence(seq, dets, Scripted(outputs), 72)
    assert (c["own"], c["twin"], c["elsewhere"], c["none"]) == (1, 1, 1, 0)
    assert c["present"] == FRAMES - 1
    # the twin (frame 2) and the turned twin (frame 3) came in frames whose detections held only the twin
    assert c["right_detection_there"] == 0
    assert c["detection_on_own_object"] == 0


def test_a_right_detection_beside_a_wrong_output_is_counted():
    seq = TwoBoxes()
    own, twin = box_grasps(count=1), box_grasps(COPY, count=1)
    dets = [Detections(GraspGroup.concat([own, twin]))] * FRAMES
    c = twins.count_sequence(seq, dets, Scripted([twin, twin, own]), 72)
    assert (c["own"], c["twin"]) == (1, 2)
    assert c["right_detection_there"] == 2 and c["detection_on_own_object"] == 2


def test_twin_sets_carry_the_grasp_onto_the_copy_only():
    truth = TwoBoxes().truth()
    sets = twins.twin_sets(truth, 1, 0, 72)
    assert list(sets) == [2]
    np.testing.assert_allclose(sets[2][0, :3, 3], box_grasps(count=1).translations[0] + COPY, atol=1e-12)
    on_copy, on_first = box_grasps(COPY, count=1), box_grasps(count=1)
    assert any_admissible(sets[2], on_copy.translations, on_copy.rotation_matrices)
    assert not any_admissible(sets[2], on_first.translations, on_first.rotation_matrices)
    with pytest.raises(KeyError):
        truth.frames[1].pose_of(3)
