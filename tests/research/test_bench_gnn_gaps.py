"""research/scripts/bench_gnn_gaps.py: context matches across a gap are scored against the box's true motion."""

from __future__ import annotations

import numpy as np
import pytest

import bench_gnn_gaps as gaps  # research/scripts/ (conftest.py)
from tracking_zoo import Detections
from tracking_zoo.testing.scene import box_grasps, box_sequence
from tz_gnn.settings import TrackerConfig

STEP = 0.01  # m per frame


def _run(tiny, offset_m: float):
    """gap_matches on a 6-frame box sequence whose later detections are the box's grasps moved by
    ``offset_m`` along y from where the box took them (random tiny weights: any best match)."""
    seq = box_sequence("box", "test", num_frames=6, step_m=STEP)
    dets = [Detections(box_grasps(np.array([STEP * j, offset_m if j else 0.0, 0.0]), count=5)
                       .with_columns(scores=0.5, track_ids=-1)) for j in range(seq.num_frames)]
    cfg = TrackerConfig(checkpoint="", model=tiny, refine=False, num_threads=1)
    cfg = cfg.with_options({"inputs.drop_from_below": False})
    return gaps.gap_matches(seq, dets, cfg, [1, 3, 5, 9])


def test_matches_on_the_moved_box_are_right_and_displacements_are_the_true_ones(tiny):
    right, moved = _run(tiny, 0.0)
    for g in (1, 3, 5):  # the box's grasps span 2.4 cm, so every best match lies within 3 cm
        assert right[g] == [1.0] * 5
        np.testing.assert_allclose(moved[g], g * STEP, atol=1e-9)
    assert right[9] == [] and moved[9] == []  # past the sequence's end
    text = gaps.table(right, moved)
    assert text.splitlines()[1].split() == ["1", "5", "1.00", "1.0"] and len(text.splitlines()) == 4


def test_matches_10_cm_from_the_truth_are_wrong(tiny):
    right, moved = _run(tiny, 0.10)
    assert right[3] == [0.0] * 5
    np.testing.assert_allclose(moved[3], 3 * STEP, atol=1e-9)
    assert pytest.approx(0.0) == np.mean(right[1] + right[5])
