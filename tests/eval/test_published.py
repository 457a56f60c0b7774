"""The published protocol: hand-made cases and exact agreement with trackeval's CLEAR."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tracking_zoo.errors import ConfigError
from tracking_zoo.eval.published import (
    PublishedSequence,
    match_angle,
    select_protocol,
    similarity,
    summarize_published,
)
from tracking_zoo.geometry import make_pose


def _pose(t, rotvec=(0.0, 0.0, 0.0)) -> np.ndarray:
    return make_pose(Rotation.from_rotvec(rotvec).as_matrix(), np.asarray(t, float))


def test_match_gate_is_10cm_30deg_without_flip():
    gt = _pose([0, 0, 0])[None]
    near = _pose([0.099, 0, 0], [0, 0, np.deg2rad(29)])
    far = _pose([0.101, 0, 0])
    turned = _pose([0, 0, 0], [0, 0, np.deg2rad(31)])
    flipped = _pose([0, 0, 0], [np.pi, 0, 0])  # the same parallel-jaw grasp, not matched without the flip
    sim = similarity(gt, np.stack([near, far, turned, flipped]))
    assert sim.tolist() == [[1.0, 0.0, 0.0, 0.0]]
    # The clamped trace saturates at 90 deg.
    assert np.degrees(match_angle(np.eye(3), flipped[:3, :3])) == pytest.approx(90.0)


def test_frame0_counts_and_mapping_is_redone_each_frame():
    a, b = _pose([0, 0, 0]), _pose([0.3, 0, 0])
    seq = PublishedSequence(np.array([1, 2]), "s")
    seq.add_arrays(np.array([0, 1]), np.stack([a, b]), np.array([0, 1]), np.stack([a, b]))  # frame 0: 2 TP
    seq.add_arrays(np.array([0, 1]), np.stack([a, b]), np.array([0, 1]), np.stack([b, a]))  # swapped: 2 TP, 2 IDSW
    seq.add_arrays(np.array([0, 1]), np.stack([a, b]), np.array([1]), np.stack([a]))  # still on 1: TP, FN, no new IDSW
    c = seq.result().counts
    assert (c.tp, c.fp, c.fn, c.idsw) == (5, 0, 1, 2)
    assert seq.result().mgta == pytest.approx((5 - 0 - 2) / 6)


def test_errors_pair_by_id_without_gate_and_nest_frames():
    seq = PublishedSequence(np.array([1, 1]), "s")
    g = np.stack([_pose([0, 0, 0]), _pose([1, 0, 0])])
    seq.add_arrays(np.array([0, 1]), g, np.array([0, 1]), g)  # frame 0: zero error
    seq.add_arrays(np.array([0, 1]), g, np.array([1]), np.stack([_pose([1.5, 0, 0], [0, 0, np.pi * 0.75])]))
    r = seq.result()
    assert r.trans_err_cm == pytest.approx((0 + 50.0) / 2)  # frame means, then their mean
    assert r.rot_err_deg == pytest.approx((0 + 135.0) / 2)  # full angle, not clamped at 90
    assert (r.counts.fp, r.counts.fn) == (1, 2)  # the far output matches neither truth


def test_summary_is_unweighted_mean_and_protocol_swaps_headline():
    seqs = []
    for n_frames in (1, 9):
        s = PublishedSequence(np.array([1]), "s")
        for j in range(n_frames):
            out = np.array([0]) if j == 0 else np.zeros(0, int)
            s.add_arrays(np.array([0]), _pose([0, 0, 0])[None], out, _pose([0, 0, 0])[None][: len(out)])
        seqs.append(s.result())
    summ = summarize_published(seqs, bootstrap_samples=50)
    assert summ["mgta_published"] == pytest.approx((1.0 + 1 / 9) / 2)
    strict = {"mgta": 0.2, "mgta_ci95": [0.1, 0.3], "trans_err_cm": 1.0, "rot_err_deg": 2.0,
              "num_gt": 5, "tp": 4, "fp": 0, "fn": 1, "idsw": 0, **summ}
    chosen = select_protocol(strict, "published")
    assert chosen["mgta"] == summ["mgta_published"] and chosen["mgta_strict"] == 0.2
    assert chosen["tp"] == summ["tp_published"] and chosen["protocol"] == "published"
    assert select_protocol(strict, "strict")["mgta"] == 0.2
    with pytest.raises(ConfigError, match="eval.protocol"):
        select_protocol(strict, "loose")


def _random_sequence(rng: np.random.Generator):
    """Truths and outputs of a random sequence: per frame (gt_ids, gt_poses, out_ids, out_poses)."""
    K, T = int(rng.integers(2, 9)), int(rng.integers(3, 16))
    base = [_pose(rng.uniform(-0.2, 0.2, 3), Rotation.random(random_state=rng).as_rotvec()) for _ in range(K)]
    frames = []
    for _ in range(T):
        gt_ids = np.nonzero(rng.random(K) > 0.15)[0]  # objects without a pose in some frames
        gt_poses = np.stack(base)[gt_ids] if gt_ids.size else np.zeros((0, 4, 4))
        out_ids = np.nonzero(rng.random(K) > 0.2)[0]
        out_poses = []
        for k in out_ids:
            src = base[int(rng.integers(K))] if rng.random() < 0.2 else base[k]  # some outputs on another target
            step = _pose(rng.normal(0, 0.05, 3), rng.normal(0, 0.3, 3))  # within or beyond 10 cm / 30 deg
            out_poses.append(src @ step)
        frames.append((gt_ids, gt_poses, out_ids, np.stack(out_poses) if out_poses else np.zeros((0, 4, 4))))
        for k in range(K):
            if rng.random() < 0.3:
                base[k] = base[k] @ _pose(rng.normal(0, 0.03, 3), rng.normal(0, 0.2, 3))
    return K, frames


def _trackeval_counts(K: int, frames) -> dict:
    from trackeval.metrics import CLEAR

    data = {
        "num_timesteps": len(frames), "num_gt_ids": K, "num_tracker_ids": K,
        "num_gt_dets": sum(len(f[0]) for f in frames), "num_tracker_dets": sum(len(f[2]) for f in frames),
        "gt_ids": [f[0] for f in frames], "tracker_ids": [f[2] for f in frames],
        "similarity_scores": [similarity(f[1], f[3]) for f in frames],
    }
    return CLEAR({"PRINT_CONFIG": False}).eval_sequence(data)


def test_agrees_exactly_with_trackeval_on_25_random_sequences():
    pytest.importorskip("trackeval")
    rng = np.random.default_rng(19)
    idsw_seen = 0
    for _ in range(25):
        K, frames = _random_sequence(rng)
        seq = PublishedSequence(np.arange(1, K + 1), "r")
        for gt_ids, gt_poses, out_ids, out_poses in frames:
            order = rng.permutation(len(out_ids))  # the evaluator sorts by id itself
            seq.add_arrays(gt_ids, gt_poses, out_ids[order], out_poses[order])
        ours, ref = seq.result(), _trackeval_counts(K, frames)
        c = ours.counts
        assert (c.tp, c.fp, c.fn, c.idsw) == (ref["CLR_TP"], ref["CLR_FP"], ref["CLR_FN"], ref["IDSW"])
        assert ours.mgta == ref["MOTA"]
        idsw_seen += c.idsw
    assert idsw_seen > 0  # the random cases exercise ID switches
