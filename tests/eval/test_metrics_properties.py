"""Property tests of the metrics' invariants: MGTA <= 1, relabelling, one far-off output."""

from __future__ import annotations

import functools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from synthetic import make_sequence

from tracking_zoo.eval.metrics import SequenceEvaluator
from tracking_zoo.frames import FrameTruth, SequenceTruth
from tracking_zoo.grasps import GraspGroup

FAST = settings(max_examples=25, deadline=None)
FRAMES, K = 5, 4
CHOICES = ("exact", "noisy", "none", "far", "other")


@functools.cache
def _base():
    seq = make_sequence(num_frames=FRAMES, num_objects=2, grasps_per_object=2, seed=3)
    return seq, seq.truth()


def _with_presence(truth: SequenceTruth, presence: np.ndarray) -> SequenceTruth:
    frames = [FrameTruth(f.object_ids, f.object_poses, f.point_object_ids, f.targets, presence[j]) for j, f in enumerate(truth.frames)]
    return SequenceTruth(frames, truth.objects)


def _permuted(truth: SequenceTruth, perm: np.ndarray) -> SequenceTruth:
    """Target k becomes target perm[k] in every frame."""
    inv = np.argsort(perm)
    frames = []
    for f in truth.frames:
        t = f.targets[inv].with_columns(track_ids=np.arange(K))
        frames.append(FrameTruth(f.object_ids, f.object_poses, f.point_object_ids, t, np.asarray(f.presence)[inv]))
    return SequenceTruth(frames, truth.objects)


@st.composite
def scenarios(draw):
    """(presence (T, K), per-frame outputs as a list of (track id, 4x4 pose))."""
    seq, truth = _base()
    presence = np.array(draw(st.lists(st.lists(st.booleans(), min_size=K, max_size=K), min_size=FRAMES, max_size=FRAMES)))
    presence[0] = True
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    outputs = [[(k, truth.frames[0].targets.poses[k]) for k in range(K)]]
    for j in range(1, FRAMES):
        poses = truth.frames[j].targets.poses
        row = []
        for k in range(K):
            choice = draw(st.sampled_from(CHOICES))
            if choice == "none":
                continue
            P = poses[k].copy()
            if choice == "noisy":
                P[:3, :3] = Rotation.from_rotvec(rng.normal(0, 0.08, 3)).as_matrix() @ P[:3, :3]
                P[:3, 3] += rng.normal(0, 0.01, 3)
            elif choice == "far":
                P[:3, 3] += [5.0, 5.0, 5.0]
            elif choice == "other":
                # near another target's grasp, never exactly on it: two outputs exactly alike and neither one a
                # target's own are a tie that only the labels can break
                P = poses[draw(st.sampled_from([i for i in range(K) if i != k]))].copy()
                P[:3, 3] += rng.normal(0, 0.002, 3)
            row.append((k, P))
        outputs.append(row)
    return presence, outputs


def _group(row, relabel=None) -> GraspGroup:
    if not row:
        return GraspGroup.empty()
    ids = np.array([k for k, _ in row]) if relabel is None else relabel[np.array([k for k, _ in row])]
    P = np.array([p for _, p in row])
    return GraspGroup.from_parts(P[:, :3, :3], P[:, :3, 3], track_ids=ids)


def _evaluate(truth: SequenceTruth, outputs, relabel=None):
    seq, _ = _base()
    ev = SequenceEvaluator(truth, "s")
    for j, frame in enumerate(seq.frames()):
        ev.add(j, frame.points, _group(outputs[j], relabel))
    return ev.result()


@FAST
@given(scenarios())
def test_mgta_is_never_above_one(scenario):
    presence, outputs = scenario
    r = _evaluate(_with_presence(_base()[1], presence), outputs)
    assert r.tp + r.fn == r.num_gt
    kept = sum(bool(presence[j, k]) for j in range(1, FRAMES) for k, _ in outputs[j])
    assert r.tp + r.fp == kept  # each counted output is one match or one false positive
    if r.num_gt:
        assert r.mgta <= 1.0
        assert r.mgta == 1.0 - (r.fn + r.fp + r.idsw) / r.num_gt


@FAST
@given(scenarios(), st.permutations(range(K)))
def test_relabelling_targets_and_outputs_together_changes_nothing(scenario, perm):
    presence, outputs = scenario
    perm = np.asarray(perm)
    truth = _with_presence(_base()[1], presence)
    a = _evaluate(truth, outputs)
    b = _evaluate(_permuted(truth, perm), outputs, relabel=perm)
    keys = ("num_gt", "tp", "fp", "fn", "idsw", "covered", "object_switches", "switched_targets")
    assert {k: getattr(a, k) for k in keys} == {k: getattr(b, k) for k in keys}
    assert a.mgta == b.mgta or (np.isnan(a.mgta) and np.isnan(b.mgta))


@FAST
@given(scenarios(), st.data())
def test_one_extra_far_off_output_lowers_mgta_by_one_over_num_gt(scenario, data):
    presence, outputs = scenario
    truth = _with_presence(_base()[1], presence)
    # Slots where one more output is possible and counted: a present target without an output.
    slots = [(j, k) for j in range(1, FRAMES) for k in range(K) if presence[j, k] and k not in {i for i, _ in outputs[j]}]
    if not slots:
        return
    j, k = data.draw(st.sampled_from(slots))
    before = _evaluate(truth, outputs)
    far = truth.frames[j].targets.poses[k].copy()
    far[:3, 3] += [3.0, -4.0, 6.0]
    more = [list(r) for r in outputs]
    more[j] = more[j] + [(k, far)]
    after = _evaluate(truth, more)
    assert (after.fp, after.fn, after.tp, after.idsw, after.num_gt) == (before.fp + 1, before.fn, before.tp, before.idsw, before.num_gt)
    assert abs((before.mgta - after.mgta) - 1.0 / before.num_gt) < 1e-12
