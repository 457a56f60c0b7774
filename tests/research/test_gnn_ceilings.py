"""research/scripts/gnn_ceilings.py: the oracle rows do what their names say on a box sliding 1 cm a frame."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import gnn_ceilings as ceilings  # research/scripts/ (conftest.py)
from tracking_zoo import Detections
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.testing.scene import box_grasps, box_sequence
from tz_gnn.settings import TrackerConfig

STEP = 0.01  # m per frame


@pytest.fixture(scope="module")
def box():
    """A 6-frame box sequence and, per frame, detections: the box's grasps where it is plus decoys 2 cm away."""
    seq = box_sequence("box", "test", num_frames=6, step_m=STEP)
    dets = []
    for j in range(seq.num_frames):
        shift = np.array([STEP * j, 0.0, 0.0])
        g = GraspGroup.concat([box_grasps(shift, count=5), box_grasps(shift + [0.0, 0.02, 0.0], count=5)])
        dets.append(Detections(g.with_columns(scores=0.5, track_ids=-1)))
    return seq, dets


@pytest.fixture
def cfg(tiny):
    """TrackerConfig(**overrides) with random tiny weights, refine off, every detection kept."""
    return lambda options={}: TrackerConfig(checkpoint="", model=tiny, refine=False, num_threads=1).with_options(
        {"inputs.drop_from_below": False, **options})


def test_true_motions_span_the_frames_since_each_target_was_last_found(box, cfg):
    seq, dets = box
    truth = seq.truth()
    frames = list(seq.frames())
    rt = ceilings.oracle_votes_runtime(cfg({"hybrid.align.dist": 0.0}))
    rt.reset(frames[0], dets[0], seq.references)
    cams = [f.camera_pose for f in frames]
    rt.lost_for[:] = [0, 2, 0]
    m = ceilings.true_motions(rt, truth, 4, cams)
    assert sorted(m) == [0, 1, 2]
    np.testing.assert_allclose(m[0][:3, 3], [STEP, 0, 0], atol=1e-12)  # found in frame 3
    np.testing.assert_allclose(m[1][:3, 3], [3 * STEP, 0, 0], atol=1e-12)  # last found in frame 1


def test_perfect_votes_track_the_truth_and_the_network_alone_does_not(box, cfg):
    """With the ICP off, the votes ceiling (truth motions) outputs every target on its truth; the
    same pipeline's own votes from random weights do not."""
    seq, dets = box
    torch.manual_seed(0)  # the random weights, whatever ran before
    res, _ = ceilings.run_sequence(seq, dets, cfg({"hybrid.align.dist": 0.0}), 72, rows=("votes_ceiling", "default"))
    assert res["votes_ceiling"].mgta == pytest.approx(1.0)
    assert res["default"].mgta < 0.9


def test_the_perfect_refiner_puts_picks_within_its_gate_on_the_truth(box, cfg):
    """Every detection lies within 5 cm of every target, so the perfect refiner makes each output right;
    with a 1 mm gate it leaves the picks as the pick row has them."""
    seq, dets = box
    truth = seq.truth()
    frames = list(seq.frames())
    res, _ = ceilings.run_sequence(seq, dets, cfg(), 72, rows=("pick", "refine_perfect"))
    assert res["refine_perfect"].mgta == pytest.approx(1.0)
    torch.manual_seed(0)  # the same random weights for both
    tight = ceilings.perfect_refiner_runtime(cfg({"pick.lost_threshold": -1e9}), gate=0.001)
    torch.manual_seed(0)
    plain = ceilings.runtimes(cfg(), ("pick",))["pick"]
    for rt in (tight, plain):
        rt.reset(frames[0], dets[0], seq.references)
    for j in range(1, seq.num_frames):
        tight.truth = ceilings.truth_sets(truth, j, 3, 72)
        a, b = tight.update(frames[j], dets[j]), plain.update(frames[j], dets[j])
        np.testing.assert_allclose(a.poses, b.poses)
