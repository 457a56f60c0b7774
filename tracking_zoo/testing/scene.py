"""Small synthetic inputs for the plugin contract suite: a box on a table, grasps on the box."""

from __future__ import annotations

import numpy as np

from ..frames import Frame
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
