"""MGTA and the other metrics: hand-made cases and a cross-check against motmetrics."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from synthetic import make_sequence

from tracking_zoo.errors import InputError
from tracking_zoo.frames import FrameTruth, ObjectInfo, SequenceTruth, Symmetry
from tracking_zoo.geometry import make_pose
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.eval.bootstrap import bootstrap_mgta_ci
from tracking_zoo.eval.metrics import (
    SequenceEvaluator,
    any_admissible,
    object_under,
    set_distances,
    summarize_split,
)


def _group(poses: np.ndarray, ids) -> GraspGroup:
    poses = np.asarray(poses).reshape(-1, 4, 4)
    return GraspGroup.from_parts(poses[:, :3, :3], poses[:, :3, 3], track_ids=np.asarray(ids, dtype=np.int64))


def _evaluate(seq, outputs_of) -> object:
    ev = SequenceEvaluator(seq.truth(), seq.name)
    for j, frame in enumerate(seq.frames()):
        ev.add(j, frame.points, outputs_of(j))
    return ev.result()


def test_perfect_tracker_scores_one():
    seq = make_sequence(num_frames=6)
    truth = seq.truth()
    r = _evaluate(seq, lambda j: truth.frames[j].targets)
    assert r.mgta == 1.0
    assert r.num_gt == 4 * 5 and r.tp == r.num_gt and r.fp == r.fn == r.idsw == 0
    assert r.row()["coverage"] == 1.0
    assert r.trans_err_cm < 1e-6 and r.rot_err_deg < 1e-3
    assert r.object_switches == 0


def test_all_lost_scores_zero_with_zero_coverage():
    seq = make_sequence(num_frames=5)
    truth = seq.truth()
    r = _evaluate(seq, lambda j: truth.frames[0].targets if j == 0 else GraspGroup.empty())
    assert r.mgta == 0.0
    assert r.row()["coverage"] == 0.0
    assert r.fn == r.num_gt == 16
    assert np.isnan(r.trans_err_cm)


def test_answers_on_another_targets_grasp_scores_below_zero():
    # From frame 2 on (index 1), every output sits on another target's grasp:
    # output 0 on target 1's, outputs 1..K-1 on target 0's.
    seq = make_sequence(num_frames=6)
    truth = seq.truth()

    def outputs(j):
        t = truth.frames[j].targets
        if j == 0:
            return t
        src = [1] + [0] * (len(t) - 1)
        return _group(t.poses[src], np.arange(len(t)))

    r = _evaluate(seq, outputs)
    assert r.mgta < 0
    K, T = 4, 6
    # frame 1: 2 switches, 2 misses, 2 false positives; later frames: 2 misses + 2 FP each
    assert r.idsw == 2 and r.fn == 2 * (T - 1) and r.fp == 2 * (T - 1)
    assert r.mgta == pytest.approx(1 - (2 + 4 * (T - 1)) / (K * (T - 1)))
    # outputs 1..3 sit on object 1 while targets 2, 3 belong to object 2: object switches
    assert r.object_switches == 2 and r.switched_targets == 2


def test_permuted_answers_switch_once_per_target():
    # CLEAR-MOT: a consistent permutation costs one ID switch per target, then matches.
    seq = make_sequence(num_frames=6)
    truth = seq.truth()
    perm = np.array([1, 0, 3, 2])
    r = _evaluate(seq, lambda j: truth.frames[j].targets if j == 0 else _group(truth.frames[j].targets.poses[perm], np.arange(4)))
    assert r.idsw == 4 and r.fp == r.fn == 0
    assert r.mgta == pytest.approx(1 - 4 / 20)


def _run(seq, outs) -> object:
    ev = SequenceEvaluator(seq.truth(), seq.name)
    for j, frame in enumerate(seq.frames()):
        ev.add(j, frame.points, outs[j])
    return ev.result()


def test_an_output_taken_over_by_another_target_counts_once():
    # Frame 1: output 0 sits on target 1's grasp (target 1 takes it: a switch) and target 0 has none.
    # Frame 2: output 0 sits midway between targets 0 and 1 (2.5 cm from each), within both gates; target 0
    # was last matched to it too, but it now belongs to target 1: one output, one match.
    seq = make_sequence(num_frames=3)
    truth = seq.truth()
    t1, t2 = truth.frames[1].targets.poses, truth.frames[2].targets.poses
    mid = t2[1].copy()
    mid[:3, 3] = (t2[0, :3, 3] + t2[1, :3, 3]) / 2
    outs = [truth.frames[0].targets, _group(t1[[1, 2, 3]], [0, 2, 3]), _group(np.stack([mid, t2[2], t2[3]]), [0, 2, 3])]
    r = _run(seq, outs)
    assert r.tp + r.fp == 6  # every output is a match or a false positive, exactly once
    assert (r.tp, r.fp, r.fn, r.idsw) == (6, 0, 2, 1)


@pytest.mark.parametrize("reverse", [False, True])
def test_an_exact_tie_goes_to_the_targets_own_output(reverse):
    # Frame 1: target 0 switches to output 1 (its own is far off). Frame 2: outputs 0 and 2 both lie exactly on
    # target 0's grasp and its last output is far off: the tie goes to its own output 0, whatever the listing
    # order, so frame 3 (every output on its own target) has no further switch.
    seq = make_sequence(num_frames=4)
    truth = seq.truth()
    far = make_pose(np.eye(3), np.array([1.0, 1.0, 1.0]))
    p1, p2, p3 = (truth.frames[j].targets.poses for j in (1, 2, 3))
    rows = [np.stack([far, p1[0], p1[2], p1[3]]), np.stack([p2[0], far, p2[0], p2[3]]), p3]
    order = np.arange(4)[::-1] if reverse else np.arange(4)
    outs = [truth.frames[0].targets] + [_group(P[order], order) for P in rows]
    r = _run(seq, outs)
    assert (r.tp, r.fp, r.fn, r.idsw) == (9, 3, 3, 2)


def _absent_from(truth: SequenceTruth, target: int, frame: int) -> SequenceTruth:
    """The truth with ``target`` absent from ``frame`` on."""
    frames = []
    for j, ft in enumerate(truth.frames):
        presence = np.ones(len(ft.targets), bool)
        presence[target] = j < frame
        frames.append(FrameTruth(ft.object_ids, ft.object_poses, ft.point_object_ids, ft.targets, presence))
    return SequenceTruth(frames, truth.objects)


def test_absent_targets_are_dont_care():
    seq = make_sequence(num_frames=4)
    truth = seq.truth()
    ev = SequenceEvaluator(_absent_from(truth, 0, 1), "s")
    far = make_pose(np.eye(3), np.array([1.0, 1.0, 1.0]))
    for j, frame in enumerate(seq.frames()):
        t = truth.frames[j].targets
        poses = t.poses.copy()
        poses[0] = far  # target 0's output is far off; it must count neither as TP nor FP
        ev.add(j, frame.points, t if j == 0 else _group(poses, np.arange(4)))
    r = ev.result()
    assert r.num_gt == 3 * 3 and r.fp == 0 and r.fn == 0 and r.mgta == 1.0
    assert r.row()["coverage"] == 1.0


def test_target_frames_record_what_the_metrics_saw():
    # target 0 perfect, target 1 on target 0's grasp from frame 1 (an FP and an FN each frame),
    # target 2 lost, target 3 absent from frame 2 on with its output far off (don't-care)
    seq = make_sequence(num_frames=4)
    truth = seq.truth()
    ev = SequenceEvaluator(_absent_from(truth, 3, 2), "s")
    far = make_pose(np.eye(3), np.array([1.0, 1.0, 1.0]))
    for j, frame in enumerate(seq.frames()):
        t = truth.frames[j].targets
        if j == 0:
            ev.add(j, frame.points, t)
            continue
        poses = np.stack([t.poses[0], t.poses[0], t.poses[3] if j < 2 else far])
        out = _group(poses, [0, 1, 3]).with_columns(scores=np.array([0.9, 0.4, 0.7]))
        ev.add(j, frame.points, out)
    r = ev.result()
    rows = {(tf.frame, tf.target): tf for tf in r.target_frames}
    assert len(r.target_frames) == 3 * 4  # every target is present or has an output in every counted frame
    for j in (1, 2, 3):
        good, wrong, lost = rows[j, 0], rows[j, 1], rows[j, 2]
        assert good.within_gate and good.matched_to == 0 and good.score == pytest.approx(0.9) and good.on_object == 1
        assert good.rot_err_deg < 1e-3 and good.trans_err_cm < 1e-4
        assert wrong.output and not wrong.within_gate and wrong.matched_to == -1 and wrong.score == pytest.approx(0.4)
        assert wrong.trans_err_cm > 0.5
        assert lost.present and not lost.output and np.isnan(lost.score) and np.isnan(lost.rot_err_deg)
    assert rows[1, 3].present and rows[1, 3].within_gate and rows[1, 3].matched_to == 3
    assert not rows[2, 3].present and rows[2, 3].output and np.isnan(rows[2, 3].rot_err_deg)  # don't-care
    # the rows agree with the totals
    assert sum(tf.present and tf.matched_to >= 0 for tf in r.target_frames) == r.tp
    assert sum(tf.present and tf.output and tf.matched_to < 0 for tf in r.target_frames) == r.fp


def test_symmetric_ground_truth_is_a_set():
    # An object with a 180 deg symmetry about its z axis: an output turned by 180 deg
    # about the object axis (through the object origin) is correct.
    T_o = make_pose(np.eye(3), np.array([0.0, 0.0, 0.5]))
    g = make_pose(Rotation.from_euler("y", 90, degrees=True).as_matrix(), np.array([0.02, 0.0, 0.5]))
    flip = make_pose(Rotation.from_euler("z", 180, degrees=True).as_matrix(), np.zeros(3))
    sym = Symmetry("discrete", transforms=np.stack([np.eye(4), flip]))
    targets = _group(g, [0]).with_columns(object_ids=1)
    ft = FrameTruth(np.array([1]), T_o[None], np.zeros(1, np.int64), targets, np.ones(1, bool))
    truth = SequenceTruth([ft, ft], {1: ObjectInfo("o", np.zeros((1, 3)), np.zeros((0, 3)), sym)})
    other = T_o @ flip @ np.linalg.inv(T_o) @ g  # 4 cm away from g, the symmetric twin
    cost, dt, dR = set_distances([truth.target_poses(1, 0)], other[None, :3, 3], other[None, :3, :3])
    assert np.isfinite(cost[0, 0]) and dt[0, 0] < 1e-9 and dR[0, 0] < 1e-6
    truth_nosym = SequenceTruth([ft, ft], {1: ObjectInfo("o", np.zeros((1, 3)), np.zeros((0, 3)), Symmetry())})
    cost2, dt2, _ = set_distances([truth_nosym.target_poses(1, 0)], other[None, :3, 3], other[None, :3, :3])
    assert np.isinf(cost2[0, 0]) and dt2[0, 0] == pytest.approx(0.04)


def test_gate_is_distance_and_angle_with_flip_symmetry():
    g = make_pose(np.eye(3), np.zeros(3))
    flipped = make_pose(np.diag([1.0, -1.0, -1.0]), np.array([0.02, 0, 0]))
    turned = make_pose(Rotation.from_euler("x", 35, degrees=True).as_matrix(), np.zeros(3))
    far = make_pose(np.eye(3), np.array([0.031, 0, 0]))
    cands = np.stack([flipped, turned, far])
    cost, dt, dR = set_distances([g[None]], cands[:, :3, 3], cands[:, :3, :3])
    assert cost[0, 0] == pytest.approx(0.02 / 0.03)  # the flip is the same grasp
    assert np.isinf(cost[0, 1]) and np.isinf(cost[0, 2])
    assert np.degrees(dR[0, 1]) == pytest.approx(35)
    assert any_admissible(g[None], cands[:, :3, 3], cands[:, :3, :3])
    assert not any_admissible(g[None], cands[1:, :3, 3], cands[1:, :3, :3])


def test_object_under_majority_and_none():
    seq = make_sequence(num_frames=1)
    frame = next(seq.frames())
    ft = seq.truth().frames[0]
    under = object_under(frame.points, ft.point_object_ids, ft.targets)
    assert under.tolist() == ft.targets.object_ids.tolist()
    air = ft.targets.transform(make_pose(np.eye(3), np.array([0.0, 0.0, -0.3])))
    assert (object_under(frame.points, ft.point_object_ids, air) == -1).all()


def test_object_under_equals_the_dense_closing_region_count():
    """The KD-tree search gives what counting every point in every closing region gives."""
    from tracking_zoo.gripper import closing_region_mask

    rng = np.random.default_rng(4)
    pts = rng.uniform(-0.08, 0.08, (3000, 3))
    ids = rng.integers(0, 4, len(pts))
    R = Rotation.random(200, random_state=5).as_matrix()
    t = rng.uniform(-0.05, 0.05, (200, 3))
    t[:20] += 0.5  # regions in the air
    g = GraspGroup.from_parts(R, t, widths=rng.uniform(0.01, 0.1, 200),
                              depths=rng.uniform(0.0, 0.04, 200))
    mask = closing_region_mask(pts, g) & (ids > 0)[None]
    dense = [int(np.bincount(ids[m]).argmax()) if m.any() else -1 for m in mask]
    assert object_under(pts, ids, g).tolist() == dense
    assert (np.array(dense) > 0).sum() > 150 and (np.array(dense) == -1).sum() > 0  # both cases occur


def test_bad_track_ids_raise():
    seq = make_sequence(num_frames=2)
    truth = seq.truth()
    ev = SequenceEvaluator(truth, "s")
    frames = list(seq.frames())
    ev.add(0, frames[0].points, truth.frames[0].targets)
    with pytest.raises(InputError, match="track ids"):
        ev.add(1, frames[1].points, _group(truth.frames[1].targets.poses[:2], [7, 7]))


def _random_case(rng, K=5, T=12, own=0.7):
    """Random truth (one object per target, random walks, ~15% absent) and random outputs (each
    target's output near its own truth with probability ``own``, else near a random target's)."""
    objects = {k + 1: ObjectInfo(f"o{k}", np.zeros((1, 3)), np.zeros((0, 3)), Symmetry()) for k in range(K)}
    base = rng.uniform(-0.04, 0.04, (K, 3))  # targets close together: ambiguous matches happen
    frames, outs = [], []
    g0 = make_pose(Rotation.random(K, rng=rng).as_matrix(), base)
    for j in range(T):
        T_o = make_pose(Rotation.from_rotvec(rng.normal(0, 0.05, (K, 3)) * j).as_matrix(), rng.normal(0, 0.005, (K, 3)) * j)
        poses = T_o @ g0
        presence = rng.random(K) > 0.15 if j else np.ones(K, bool)
        targets = _group(poses, np.arange(K)).with_columns(object_ids=np.arange(1, K + 1))
        frames.append(FrameTruth(np.arange(1, K + 1), T_o, np.zeros(1, np.int64), targets, presence))
        if j == 0:
            outs.append(targets)
            continue
        out_poses, ids = [], []
        for k in range(K):
            u = rng.random()
            if u < 0.15:
                continue  # lost
            src = k if u < own else int(rng.integers(K))  # near own truth or near another's
            noise = make_pose(Rotation.from_rotvec(rng.normal(0, 0.25, 3)).as_matrix(), rng.normal(0, 0.015, 3))
            p = poses[src].copy()
            p[:3, :3] = p[:3, :3] @ noise[:3, :3]
            p[:3, 3] += noise[:3, 3]
            out_poses.append(p)
            ids.append(k)
        outs.append(_group(np.array(out_poses).reshape(-1, 4, 4), ids))
    truth = SequenceTruth(frames, {k: v for k, v in objects.items()})
    return truth, outs


def test_matches_motmetrics_on_random_sequences():
    # motmetrics lets a target continue with its last output even after another target has taken that output
    # (the first target in id order wins); here only the output's last target may continue. The two agree
    # exactly on every sequence whose motmetrics run never meets that case, checked on that run's own pairings.
    mm = pytest.importorskip("motmetrics")
    rng = np.random.default_rng(0)
    results, mm_totals, compared = [], np.zeros(4), 0
    for case in range(40):
        truth, outs = _random_case(rng, own=0.85)
        K = len(truth.frames[0].targets)
        ev = SequenceEvaluator(truth, f"r{case}")
        acc = mm.MOTAccumulator(auto_id=False)
        acc.update(np.arange(K), np.arange(K), np.zeros((K, K)), frameid=0)  # frame 1 fixes the mapping
        last = {k: k for k in range(K)}  # motmetrics' pairings: target -> output, output -> target
        owner = dict(last)
        taken_over = False
        pts = np.zeros((1, 3))
        for j, out in enumerate(outs):
            ev.add(j, pts, out)
            if j == 0:
                continue
            present = truth.frames[j].presence
            oids = np.nonzero(present)[0]
            keep = present[out.track_ids]
            hids = out.track_ids[keep]
            sets = [truth.target_poses(j, int(k)) for k in oids]
            cost, _, _ = set_distances(sets, out.translations[keep], out.rotation_matrices[keep])
            col = {int(h): c for c, h in enumerate(hids)}
            taken_over |= any(last[int(k)] in col and np.isfinite(cost[g, col[last[int(k)]]]) and owner[last[int(k)]] != k
                              for g, k in enumerate(oids))
            acc.update(oids, hids, np.where(np.isfinite(cost), cost, np.nan), frameid=j)
            for _, e in acc.mot_events.loc[j].iterrows():
                if e["Type"] in ("MATCH", "SWITCH"):
                    last[int(e["OId"])], owner[int(e["HId"])] = int(e["HId"]), int(e["OId"])
        r = ev.result()
        n_out = sum(int(truth.frames[j].presence[o.track_ids].sum()) for j, o in enumerate(outs) if j)
        assert r.tp + r.fp == n_out and r.tp + r.fn == r.num_gt, f"case {case}"
        if taken_over:
            continue
        ev_ = acc.mot_events
        ev_ = ev_[ev_.index.get_level_values("FrameId") > 0]
        counts = ev_["Type"].value_counts()
        n_miss, n_fp, n_sw = counts.get("MISS", 0), counts.get("FP", 0), counts.get("SWITCH", 0)
        n_obj = sum(int(truth.frames[j].presence.sum()) for j in range(1, len(outs)))
        assert (r.fn, r.fp, r.idsw, r.num_gt) == (n_miss, n_fp, n_sw, n_obj), f"case {case}"
        assert r.tp == counts.get("MATCH", 0) + n_sw
        mota = 1 - (n_miss + n_fp + n_sw) / n_obj
        assert r.mgta == pytest.approx(mota, abs=1e-12)
        results.append(r)
        mm_totals += [n_miss, n_fp, n_sw, n_obj]
        compared += 1
    assert compared >= 8
    split = summarize_split(results, bootstrap_samples=200)
    assert split["mgta"] == pytest.approx(1 - mm_totals[:3].sum() / mm_totals[3])
    assert split["mgta_ci95"][0] <= split["mgta"] <= split["mgta_ci95"][1]
    assert sum(r.idsw for r in results) > 0 and sum(r.fp for r in results) > 0  # the cases exercise switches


def test_bootstrap_interval():
    errors = np.array([1, 5, 2, 8, 0, 3], float)
    gts = np.full(6, 10.0)
    lo, hi = bootstrap_mgta_ci(errors, gts, samples=500, seed=1)
    point = 1 - errors.sum() / gts.sum()
    assert lo < point < hi and 0.0 <= lo and hi <= 1.0
    assert bootstrap_mgta_ci(errors[:1], gts[:1]) == (0.9, 0.9)
    assert bootstrap_mgta_ci(errors, gts, samples=500, seed=1) == (lo, hi)  # seeded
