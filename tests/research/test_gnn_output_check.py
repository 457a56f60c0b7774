"""research/scripts/gnn_output_check.py: its recorder runs the hybrid, and its signals tell a placed output from a moved one."""

from __future__ import annotations

import gnn_output_check as check  # research/scripts/ (conftest.py)
import numpy as np

from tracking_zoo import Detections
from tracking_zoo.testing.scene import box_grasps, box_sequence
from tz_gnn.settings import TrackerConfig


def test_signals_fall_when_an_output_moves_off_the_object(tiny):
    seq = box_sequence("box", "test", num_frames=3, step_m=0.005)
    frames = list(seq.frames())
    dets = [Detections(box_grasps(np.array([0.005 * j, 0, 0]), count=5).with_columns(scores=0.5, track_ids=-1))
            for j in range(3)]
    rt = check.recorder(TrackerConfig(checkpoint="", model=tiny, num_threads=1).with_options({"inputs.drop_from_below": False}))
    rt.reset(frames[0], dets[0], seq.references)
    for f, d in zip(frames[1:], dets[1:]):
        out = rt.update(f, d)
    assert len(out) == 3  # the ICP holds the box
    ks = [int(k) for k in out.track_ids]
    placed = check.signals(rt, ks, out.scores)
    assert set(placed) == set(check.SIGNALS)
    assert np.all(placed["within_5mm"] > 0.9)
    for k in ks:  # the same outputs 4 cm to the side, off the box
        rt.estimate[k] = rt.estimate[k].copy()
        rt.estimate[k][:3, 3] += [0.04, 0.0, 0.0]
    moved = check.signals(rt, ks, out.scores)
    assert np.all(moved["within_5mm"] < placed["within_5mm"] - 0.3)
    right = np.array([True] * 3 + [False] * 3)
    assert check.auc(right, np.concatenate([placed["within_5mm"], moved["within_5mm"]])) == 1.0
