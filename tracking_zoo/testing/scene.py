"""Small synthetic inputs for the plugin contract suite: a box on a table, grasps on the box."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ..frames import Frame, FrameTruth, ObjectInfo, SequenceTruth, Symmetry
from ..grasps import GraspGroup

#: Camera intrinsics of the synthetic frames (640 x 360, about 70 deg horizontal field of view).
INTRINSICS = np.array([[457.0, 0.0, 320.0], [0.0, 457.0, 180.0], [0.0, 0.0, 1.0]])


def box_frame(shift: np.ndarray | None = None, index: int = 0, n: int = 6000, seed: int = 0) -> Frame:
    """A camera-frame cloud (n, 3): a table 0.6 m ahead and a 6 x 4 x 7 cm box on it, moved by ``shift`` (3,) m."""
    rng = np.random.default_rng(seed)
    shift = np.zeros(3) if shift is None else np.asarray(shift, np.float64)
    n_box = n // 3
    table = np.c_[rng.uniform(-0.25, 0.25, (n - n_box, 2)), 0.6 + rng.normal(0, 0.001, n - n_box)]
    box = rng.uniform([-0.03, -0.02, 0.53], [0.03, 0.02, 0.6], (n_box, 3)) + shift
    pts = np.concatenate([table, box])
    colors = np.concatenate([np.full((n - n_box, 3), 0.6), np.tile([0.8, 0.2, 0.2], (n_box, 1))])
    return Frame(pts, colors, 0.1 * index, INTRINSICS, np.eye(4), (640, 360), index)


def box_grasps(shift: np.ndarray | None = None, count: int = 3) -> GraspGroup:
    """``count`` top-down grasps (approach +z, closing x) across the box, track ids 0..count-1."""
    shift = np.zeros(3) if shift is None else np.asarray(shift, np.float64)
    approach, closing = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    R = np.column_stack([approach, closing, np.cross(approach, closing)])
    ts = np.stack([np.array([0.0, y, 0.54]) + shift for y in np.linspace(-0.012, 0.012, count)])
    return GraspGroup.from_parts(np.repeat(R[None], count, axis=0), ts, widths=0.07, track_ids=np.arange(count))


#: The box's half extents (m) and its centre in the camera frame before any shift.
BOX_HALF = np.array([0.03, 0.02, 0.035])
BOX_CENTER = np.array([0.0, 0.0, 0.565])


@dataclass
class BoxSequence:
    """A box sliding along the camera's x axis (the :class:`tracking_zoo.Sequence` protocol)."""

    name: str
    split: str
    num_frames: int
    step_m: float = 0.004
    seed: int = 0

    def _shift(self, j: int) -> np.ndarray:
        return np.array([self.step_m * j, 0.0, 0.0])

    @property
    def references(self) -> GraspGroup:
        """The targets in frame 0 (track ids 0..2); object ids are not part of a tracker's input."""
        return box_grasps().with_columns(object_ids=-1)

    def frames(self) -> Iterator[Frame]:
        """The frames in order."""
        for j in range(self.num_frames):
            yield box_frame(self._shift(j), index=j, seed=self.seed * 1000 + j)

    def truth(self) -> SequenceTruth:
        """Ground truth: the box (object 1) and the targets moved with it, all present."""
        corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * BOX_HALF
        faces = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                          [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
        frames = []
        for j in range(self.num_frames):
            shift = self._shift(j)
            pose = np.eye(4)
            pose[:3, 3] = BOX_CENTER + shift
            n = len(box_frame(shift, index=j).points)
            ids = np.zeros(n, np.int64)
            ids[n - n // 3:] = 1
            targets = box_grasps(shift).with_columns(object_ids=1)
            frames.append(FrameTruth(np.array([1]), pose[None], ids, targets, np.ones(len(targets), bool)))
        return SequenceTruth(frames, {1: ObjectInfo("box", corners, faces, Symmetry())})


def box_sequence(name: str, split: str, num_frames: int = 5, step_m: float = 0.004, seed: int = 0) -> BoxSequence:
    """A :class:`BoxSequence` of ``num_frames`` frames, the box moving ``step_m`` m per frame."""
    return BoxSequence(name, split, num_frames, step_m, seed)
