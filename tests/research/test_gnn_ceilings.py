"""research/scripts/gnn_ceilings.py: the oracle rows do what their names say on a box sliding 1 cm a frame."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import gnn_ceilings as ceilings  # research/scripts/ (conftest.py)
from plugins.gnn.conftest import box_with_decoys
from tz_gnn.settings import TrackerConfig

STEP = 0.01  # m per frame


@pytest.fixture(scope="module")
def box():
    """A 6-frame box sequence and, per frame, detections: the box's grasps where it is plus decoys 2 cm away."""
    return box_with_decoys(STEP, [0.0, 0.02, 0.0])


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


def test_refine_on_ceiling_refines_the_truth_nearest_detection_under_follow(box, cfg):
    """Under ``pick.match_to=follow`` the pipeline scores through its follow step: the oracle row must
    still hand the truth-nearest detection to the refiner. Untrained memory-refiner heads are the
    identity, so its outputs are those detections, where the network's own follow pick is not always."""
    seq, dets = box
    truth = seq.truth()
    frames = list(seq.frames())
    follow = cfg({"pick.match_to": "follow"})
    torch.manual_seed(0)
    oracle = ceilings.oracle_runtime(follow)
    torch.manual_seed(0)
    plain = ceilings.runtimes(follow, ("pick",))["pick"]
    for rt in (oracle, plain):
        rt.reset(frames[0], dets[0], seq.references)
    differs = 0
    for j in range(1, seq.num_frames):
        sets = ceilings.truth_sets(truth, j, 3, 72)
        oracle.truth = sets
        a, b = oracle.update(frames[j], dets[j]), plain.update(frames[j], dets[j])
        assert sorted(a.track_ids.tolist()) == [k for k, s in enumerate(sets) if s is not None]
        for i, k in enumerate(a.track_ids):
            best = dets[j].grasps.poses[ceilings.nearest(sets[k], dets[j].grasps)[0]]
            np.testing.assert_allclose(a.poses[i], best, atol=1e-6)
            differs += not np.allclose(b.poses[np.nonzero(b.track_ids == k)[0][0]], best, atol=1e-6)
    assert differs > 0  # the random network's pick: what the row showed before the follow step was replaced
    torch.manual_seed(0)
    res, _ = ceilings.run_sequence(seq, dets, follow, 72, rows=("pick_ceiling", "refine_on_ceiling"))
    assert res["refine_on_ceiling"].mgta == pytest.approx(res["pick_ceiling"].mgta)


def test_the_pick_diagnosis_rows_follow_the_pipelines_own_picks(box, cfg):
    """``diagnose_sequence`` (``--pick-diagnosis``), refinement off, so each output is its pick: per
    present target-frame the pick's gate column is the plain pipeline's output in the gate, the frame
    before's column is the previous row's output, and the rank of the first right detection is 0
    exactly where the pick is right."""
    seq, dets = box
    truth = seq.truth()
    frames = list(seq.frames())
    follow = cfg({"pick.match_to": "follow"})
    torch.manual_seed(0)
    rows = ceilings.diagnose_sequence(seq, dets, follow, 72)
    torch.manual_seed(0)
    plain = ceilings.runtimes(follow, ("pick",))["pick"]
    plain.reset(frames[0], dets[0], seq.references)
    expected, before = [], {k: True for k in range(3)}  # frame 1: the references are 1 cm from the truth
    for j in range(1, seq.num_frames):
        out = plain.update(frames[j], dets[j])
        for k, sets in enumerate(ceilings.truth_sets(truth, j, 3, 72)):
            if sets is None:
                continue
            right = bool(ceilings.in_gate(sets, out.poses[out.track_ids == k])[0])
            expected.append((right, before[k]))
            before[k] = right
    assert rows.shape == (len(expected), 5)
    np.testing.assert_array_equal(rows[:, [0, 1]], np.array(expected, dtype=float))
    np.testing.assert_array_equal(rows[:, 4], rows[:, 0])  # unrefined: the output is the pick
    assert rows[:, 2].all()  # every detection is scored and the box's own grasps are there
    np.testing.assert_array_equal(rows[:, 3] == 0, rows[:, 0] == 1)
    assert 0.0 < rows[:, 0].mean() < 1.0  # random weights: some picks right, some wrong


def test_the_pick_diagnosis_table_gives_the_shares_of_its_rows():
    # pick, before, any, rank, output: four target-frames
    a = np.array([[1, 1, 1, 0, 1], [0, 1, 1, 4, 1], [0, 0, 1, 2, 0], [1, 0, 1, 0, 1]], dtype=float)
    table = ceilings.diagnosis_table(a)
    assert "| pick in the gate | 0.500 |" in table
    assert "| output (refined) in the gate | 0.750 |" in table
    assert "| pick in the gate, frame before's output in it | 0.500 |" in table
    assert "| pick in the gate, frame before's output not | 0.500 |" in table
    assert "median (p75) rank of the first | 3 (4) |" in table
    assert "| target-frames | 4 |" in table


def test_overrides_may_follow_the_rows():
    args = ceilings.parse_args(["--sequences", "4", "a.b=1", "--rows", "pick", "tracker.pick.match_to=follow", "pick_refined"])
    assert args.rows == ["pick", "pick_refined"]
    assert args.overrides == ["a.b=1", "tracker.pick.match_to=follow"]
    with pytest.raises(SystemExit):
        ceilings.parse_args(["--rows", "pick", "no_such_row"])
