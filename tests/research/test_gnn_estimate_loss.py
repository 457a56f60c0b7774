"""research/scripts/gnn_estimate_loss.py: the stages of the placed pick's estimate on a box sliding 1 cm a frame."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import gnn_estimate_loss as loss  # research/scripts/ (conftest.py)
from plugins.gnn.conftest import box_with_decoys
from tracking_zoo.eval.settings import EvalConfig
from tz_gnn.settings import TrackerConfig


@pytest.fixture(scope="module")
def box():
    """A 6-frame box sequence (3 targets) and its detections: the box's grasps plus decoys 2 cm away."""
    return box_with_decoys(0.01, [0.0, 0.02, 0.0])


def _rows(box, tiny, **options) -> np.ndarray:
    seq, dets = box
    torch.manual_seed(0)  # the random tiny weights, whatever ran before
    cfg = TrackerConfig(checkpoint="", model=tiny, refine=False, num_threads=1).with_options(
        {"inputs.drop_from_below": False, "pipeline": "pick", "pick.match_to": "follow", "pick.place": "hybrid",
         "pick.lost_threshold": -1e9, **options})
    return loss.probe_sequence(seq, dets, cfg, EvalConfig().revolution_steps, 0)


def column(rows: np.ndarray, name: str) -> np.ndarray:
    return rows[:, loss.FIELDS.index(name)]


def test_the_aligned_estimate_follows_the_box_and_no_target_is_lost(box, tiny):
    rows = _rows(box, tiny)
    assert rows.shape == (15, len(loss.FIELDS))  # 3 targets x 5 frames after the reference
    np.testing.assert_allclose(column(rows, "move_cm"), 1.0, atol=1e-6)  # the true motion a frame
    assert (column(rows, "est_in") == 1).all() and (column(rows, "truth_icp_in") == 1).all()
    assert (column(rows, "fit") > 0.9).all()
    assert "targets lost at least once" not in loss.report(rows)


def test_without_the_icp_the_estimate_is_left_behind_and_the_report_says_so(box, tiny):
    rows = _rows(box, tiny, **{"hybrid.align.dist": 0.0})
    assert (column(rows, "est_in") == 0).any()
    assert (column(rows, "truth_icp_in") == 1).all()  # the probe's own ICP from the truth still lands
    report = loss.report(rows)
    assert "left behind" in report and "targets lost at least once / targets" in report
