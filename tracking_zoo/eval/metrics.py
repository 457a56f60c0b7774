"""Tracking metrics as docs/definitions.md defines them: MGTA (CLEAR-MOT over targets),
coverage, detector recall, translation / rotation errors and object switches,
per frame (:class:`FrameStats`), per sequence (:class:`SequenceEvaluator` ->
:class:`SequenceResult`) and per split (:func:`summarize_split`).

Definitions (docs/definitions.md, "Metrics"):

* Grasp distance: :func:`tracking_zoo.geometry.pairwise_grasp_distance`
  (flip-symmetric rotation angle). For a symmetric object the ground truth is
  the set of poses over its symmetry (``SequenceTruth.target_poses``); an
  output and a target are *admissible* when some element of the set lies
  within 3 cm AND 30 deg, and their cost is the smallest ``dt / 3 cm + dR /
  30 deg`` over the admissible elements. Reported errors (``dt``, ``dR``) are
  those of the set element with the smallest cost.
* Frame 0 fixes the mapping target k <-> output k and is not counted.
* In a frame where target k is absent, an output with track id k is ignored
  (don't-care) and target k is no ground truth of that frame.
* Matching follows CLEAR-MOT as ``motmetrics.MOTAccumulator.update``: a target
  keeps its previous output when that pair is still admissible and the output was
  last matched to this target (motmetrics lets the first target in id order keep
  an output another target has since taken); the rest is assigned by a
  minimum-cost assignment that first maximises the number of admissible pairs,
  exact ties going to a target's own output; a target matched to an output other
  than the one it was last matched to is an ID switch. Both rules keep the result
  independent of the targets' labels and order. This module is written here
  rather than calling motmetrics so that the harness has no pandas dependency and
  works per frame; ``tests/eval/test_metrics.py`` checks it against motmetrics.
* Object switches: the object under an output is the majority ground-truth
  object id (> 0) among the observed points inside its closing region, or
  none. A switch is a frame where the object under target k's output is an
  object other than k's own after a frame where it was k's own (frame 0 counts
  as on the target: the reference lies on it). Frames without an output, or
  whose closing region holds no object point, leave the state unchanged.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

from ..conventions import SAME_GRASP_ANGLE, SAME_GRASP_DIST
from ..errors import InputError
from ..frames import SequenceTruth
from ..geometry import grasp_rotation_distance
from ..gripper import FINGER_LENGTH, closing_region_mask
from ..grasps import GraspGroup
from .bootstrap import bootstrap_mgta_ci, mgta

GATE_T = SAME_GRASP_DIST  # m
GATE_R = SAME_GRASP_ANGLE  # rad
TIE_BREAK = 1e-9  # added to the cost of every pair but a target's own: far below any real cost difference


# -- distances ------------------------------------------------------------------


def set_distances(
    truth_sets: list[np.ndarray], t: np.ndarray, R: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distances from ground-truth sets to grasps.

    truth_sets: G arrays (S_g, 4, 4), one set of equivalent ground-truth poses per
    target; t (H, 3), R (H, 3, 3): the grasps. Returns ``cost`` (G, H) (the
    smallest ``dt/3cm + dR/30deg`` over admissible set elements, inf where none is
    admissible), ``dt`` (G, H) m and ``dR`` (G, H) rad of the set element with the
    smallest cost (admissible or not).
    """
    G, H = len(truth_sets), len(t)
    cost = np.full((G, H), np.inf)
    dt_best = np.full((G, H), np.nan)
    dR_best = np.full((G, H), np.nan)
    if G == 0 or H == 0:
        return cost, dt_best, dR_best
    t = np.asarray(t, dtype=np.float64)
    R = np.asarray(R, dtype=np.float64)
    for g, poses in enumerate(truth_sets):
        dt = np.linalg.norm(poses[:, None, :3, 3] - t[None], axis=-1)  # (S, H)
        dR = grasp_rotation_distance(poses[:, None, :3, :3], R[None])  # (S, H)
        c = dt / GATE_T + dR / GATE_R
        best = np.argmin(c, axis=0)
        cols = np.arange(H)
        dt_best[g], dR_best[g] = dt[best, cols], dR[best, cols]
        adm = (dt <= GATE_T) & (dR <= GATE_R)
        cost[g] = np.where(adm, c, np.inf).min(axis=0)
    return cost, dt_best, dR_best


def any_admissible(truth_set: np.ndarray, t: np.ndarray, R: np.ndarray) -> bool:
    """Whether any grasp (t (M, 3), R (M, 3, 3)) is admissible to a ground-truth set (S, 4, 4)."""
    if len(t) == 0:
        return False
    dt = np.linalg.norm(truth_set[:, None, :3, 3] - np.asarray(t)[None], axis=-1)  # (S, M)
    s, m = np.nonzero(dt <= GATE_T)  # rotations only where the centres are close
    if s.size == 0:
        return False
    dR = grasp_rotation_distance(truth_set[s, :3, :3], np.asarray(R)[m])
    return bool(np.any(dR <= GATE_R))


def assign(cost: np.ndarray) -> list[tuple[int, int]]:
    """Minimum-cost assignment on ``cost`` (G, H) (inf = not allowed) that first
    maximises the number of allowed pairs; returns the allowed pairs (g, h).

    Inadmissible pairs get a cost larger than any assignment of admissible ones
    could reach (motmetrics' ``add_expensive_edges`` does the same).
    """
    if cost.size == 0:
        return []
    ok = np.isfinite(cost)
    if not ok.any():
        return []
    big = (np.abs(cost[ok]).max() + 1.0) * (2 * min(cost.shape) + 1)
    rows, cols = linear_sum_assignment(np.where(ok, cost, big))
    return [(int(r), int(c)) for r, c in zip(rows, cols) if ok[r, c]]


def object_under(points: np.ndarray, point_object_ids: np.ndarray, grasps: GraspGroup) -> np.ndarray:
    """(M,) int64: the majority object id (> 0) among ``points`` (N, 3) inside each
    grasp's closing region, or -1 when the region holds no object point."""
    out = np.full(len(grasps), -1, dtype=np.int64)
    ids = np.asarray(point_object_ids, dtype=np.int64)
    on = ids > 0
    if len(grasps) == 0 or not on.any():
        return out
    pts, ids = np.asarray(points, dtype=np.float64)[on], ids[on]
    # Only points within the ball around each grasp centre that holds its closing-region box are tested
    # (the dense (M, N) mask costs about 0.7 s for 256 grasps on 20,000 points).
    d = grasps.depths
    reach = np.sqrt(np.maximum(np.abs(d), np.abs(d - FINGER_LENGTH)) ** 2 + (grasps.widths / 2) ** 2 + (grasps.heights / 2) ** 2)
    near = cKDTree(pts).query_ball_point(grasps.translations, reach * (1 + 1e-9))
    for i, cand in enumerate(near):
        if not cand:
            continue
        cand = np.asarray(cand)
        inside = ids[cand[closing_region_mask(pts[cand], grasps[i : i + 1])[0]]]
        if inside.size:
            out[i] = int(np.bincount(inside).argmax())
    return out


# -- per frame / per sequence -------------------------------------------------------


@dataclass
class FrameStats:
    """Counts of one counted frame (index >= 1) of one sequence.

    num_gt: present targets; tp / fp / fn / idsw: CLEAR-MOT events; covered:
    present targets with an output (tp counts every matched pair, switched ones
    included, as TrackEval does: tp + fn = num_gt); detected: present targets with an admissible
    detection (-1 when no detections were given); trans_err_cm / rot_err_deg:
    mean error of the outputs of present targets to their own ground truth
    (NaN when none); switches: object-switch events.
    """

    index: int
    num_gt: int = 0
    tp: int = 0
    fp: int = 0
    fn: int = 0
    idsw: int = 0
    covered: int = 0
    detected: int = -1
    trans_err_cm: float = float("nan")
    rot_err_deg: float = float("nan")
    switches: int = 0


@dataclass
class TargetFrame:
    """One target in one counted frame, as the metrics saw it (``per_output.csv`` rows).

    present: the target is present (else its output, if any, is don't-care);
    output: the tracker gave an output with the target's track id; score: that
    output's score (NaN without one); trans_err_cm / rot_err_deg: the output's
    distance to the target's own ground truth (NaN unless present and output);
    within_gate: that distance is admissible (3 cm and 30 deg); matched_to: the
    target whose ground truth CLEAR-MOT matched the output to (-1: a false
    positive or don't-care); on_object: 1 / 0 when the object under the output
    is / is not the target's, -1 when none is (or no output).
    """

    frame: int
    target: int
    present: bool
    output: bool
    score: float = float("nan")
    trans_err_cm: float = float("nan")
    rot_err_deg: float = float("nan")
    within_gate: bool = False
    matched_to: int = -1
    on_object: int = -1


@dataclass
class SequenceResult:
    """Totals of one sequence over its counted frames (see :class:`FrameStats`).

    trans_err_cm / rot_err_deg: mean over all target-frames with an output and a
    present target (NaN when there is none). targets: K; switched_targets: how
    many targets had at least one object switch.
    """

    name: str
    frames: int
    targets: int
    num_gt: int = 0
    tp: int = 0
    fp: int = 0
    fn: int = 0
    idsw: int = 0
    covered: int = 0
    detected: int = 0
    trans_err_cm: float = float("nan")
    rot_err_deg: float = float("nan")
    object_switches: int = 0
    switched_targets: int = 0
    per_frame: list[FrameStats] = field(default_factory=list, repr=False)
    target_frames: list[TargetFrame] = field(default_factory=list, repr=False)

    @property
    def mgta(self) -> float:
        """1 - (FN + FP + IDSW) / GT of this sequence (NaN without ground truth)."""
        return mgta(self.fn + self.fp + self.idsw, self.num_gt)

    def row(self) -> dict:
        """A flat dict (``per_sequence.csv`` columns, without timings)."""
        d = {k: v for k, v in asdict(self).items() if k not in ("per_frame", "target_frames")}
        d["mgta"] = self.mgta
        d["coverage"] = _ratio(self.covered, self.num_gt)
        d["detector_recall"] = _ratio(self.detected, self.num_gt)
        return d


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 else float("nan")


class SequenceEvaluator:
    """Accumulates the metrics of one sequence, frame by frame, in order.

    ``truth``: the sequence's ground truth (targets 0..K-1 = the track ids of the
    references). Call :meth:`add` for frame 0 (fixes the mapping; not counted)
    and then every later frame; :meth:`result` gives the totals.
    """

    def __init__(self, truth: SequenceTruth, name: str = "", revolution_steps: int = 72) -> None:
        self.truth = truth
        self.name = name
        self.steps = revolution_steps
        first = truth.frames[0].targets
        self.K = len(first)
        self.target_objects = first.object_ids.copy()
        self._next = 0
        self._mapping: dict[int, int] = {}  # target -> output (track id) last matched
        self._owner: dict[int, int] = {}  # output (track id) -> target last matched to it
        self._on_target = np.ones(self.K, dtype=bool)
        self._switched = np.zeros(self.K, dtype=bool)
        self._frames: list[FrameStats] = []
        self._target_frames: list[TargetFrame] = []
        self._dt: list[float] = []
        self._dR: list[float] = []

    def add(self, j: int, points: np.ndarray, outputs: GraspGroup, detections: GraspGroup | None = None) -> FrameStats | None:
        """Add frame ``j``: the observed points (N, 3) of that frame, the tracker's
        outputs (track ids = targets) and optionally the detections (for
        detector recall). Returns the frame's :class:`FrameStats` (None for frame 0).
        """
        if j != self._next:
            raise InputError(f"sequence {self.name}: frames must be added in order; expected {self._next}, got {j}")
        if j >= len(self.truth.frames):
            raise InputError(f"sequence {self.name}: frame {j} has no ground truth ({len(self.truth.frames)} frames)")
        self._next += 1
        ids = np.asarray(outputs.track_ids)
        if len(np.unique(ids)) != len(ids) or np.any((ids < 0) | (ids >= self.K)):
            raise InputError(
                f"sequence {self.name}, frame {j}: tracker output track ids {ids.tolist()} must be distinct "
                f"and in 0..{self.K - 1}"
            )
        if j == 0:
            self._mapping = {k: k for k in range(self.K)}
            self._owner = {k: k for k in range(self.K)}
            return None

        ft = self.truth.frames[j]
        present = np.asarray(ft.presence, dtype=bool)[: self.K]
        stats = FrameStats(index=j, num_gt=int(present.sum()))
        rows = {k: TargetFrame(j, k, bool(present[k]), False) for k in range(self.K)}
        self._count_switches(object_under(points, ft.point_object_ids, outputs), outputs, rows, stats)

        # Don't-care: outputs of absent targets are dropped.
        keep = present[ids] if len(ids) else np.zeros(0, bool)
        out = outputs[np.nonzero(keep)[0]]
        hids = out.track_ids
        oids = np.nonzero(present)[0]
        sets = [self.truth.target_poses(j, int(k), self.steps) for k in oids]
        cost, dt, dR = set_distances(sets, out.translations, out.rotation_matrices)
        self._own_target_errors(oids, hids, cost, dt, dR, rows, stats)
        self._match(oids, hids, cost, rows, stats)
        if detections is not None:
            dt_, dR_ = detections.translations, detections.rotation_matrices
            stats.detected = sum(any_admissible(s, dt_, dR_) for s in sets)
        self._frames.append(stats)
        self._target_frames.extend(r for r in rows.values() if r.present or r.output)
        return stats

    def _count_switches(self, under: np.ndarray, outputs: GraspGroup, rows: dict[int, TargetFrame],
                        stats: FrameStats) -> None:
        """Object switches of one frame, from the object under each output (``under`` (H,), -1: none);
        independent of presence: an output on another object is a switch."""
        for k, obj, score in zip(outputs.track_ids, under, outputs.scores):
            rows[int(k)].output, rows[int(k)].score = True, float(score)
            rows[int(k)].on_object = -1 if obj < 0 else int(obj == self.target_objects[k])
            if obj < 0:
                continue
            if obj == self.target_objects[k]:
                self._on_target[k] = True
            elif self._on_target[k]:
                self._on_target[k] = False
                self._switched[k] = True
                stats.switches += 1

    def _own_target_errors(self, oids: np.ndarray, hids: np.ndarray, cost: np.ndarray, dt: np.ndarray,
                           dR: np.ndarray, rows: dict[int, TargetFrame], stats: FrameStats) -> None:
        """Each output's errors to its own target's set (present targets ``oids`` (G,), outputs
        ``hids`` (H,); ``cost``, ``dt``, ``dR`` (G, H)) and the frame's coverage."""
        row_of = {int(k): g for g, k in enumerate(oids)}
        errs_t, errs_r = [], []
        for h, k in enumerate(hids):
            g = row_of[int(k)]
            errs_t.append(dt[g, h])
            errs_r.append(dR[g, h])
            r = rows[int(k)]
            r.trans_err_cm, r.rot_err_deg = float(dt[g, h] * 100.0), float(np.degrees(dR[g, h]))
            r.within_gate = bool(np.isfinite(cost[g, h]))
        stats.covered = len(hids)
        if errs_t:
            stats.trans_err_cm = float(np.mean(errs_t) * 100.0)
            stats.rot_err_deg = float(np.degrees(np.mean(errs_r)))
            self._dt.extend(errs_t)
            self._dR.extend(errs_r)

    def _match(self, oids: np.ndarray, hids: np.ndarray, cost: np.ndarray, rows: dict[int, TargetFrame],
               stats: FrameStats) -> None:
        """CLEAR-MOT matching of one frame: 1. keep the still-admissible previous pairs; 2. assign
        the rest; counts tp, idsw, fn and fp."""
        matched_o = np.zeros(len(oids), bool)
        matched_h = np.zeros(len(hids), bool)
        col_of = {int(k): h for h, k in enumerate(hids)}
        for g, k in enumerate(oids):
            prev = self._mapping.get(int(k))
            h = col_of.get(prev) if prev is not None else None
            # Only the target an output was last matched to keeps it, so that one output is never
            # counted for two targets and the result does not depend on the targets' order.
            if h is not None and self._owner.get(prev) == int(k) and np.isfinite(cost[g, h]):
                matched_o[g] = matched_h[h] = True
                rows[int(hids[h])].matched_to = int(k)
                stats.tp += 1
        rest = cost.copy()
        rest[matched_o, :] = np.inf
        rest[:, matched_h] = np.inf
        # Exact ties go to a target's own output (track id = target), never to the labels' order.
        own = oids[:, None] == hids[None, :]
        for g, h in assign(np.where(own, rest, rest + TIE_BREAK)):
            k, hid = int(oids[g]), int(hids[h])
            stats.tp += 1
            if k in self._mapping and self._mapping[k] != hid:
                stats.idsw += 1
            self._mapping[k] = hid
            self._owner[hid] = k
            rows[hid].matched_to = k
            matched_o[g] = matched_h[h] = True
        stats.fn = int((~matched_o).sum())
        stats.fp = int((~matched_h).sum())

    def result(self) -> SequenceResult:
        """Totals over the frames added so far."""
        r = SequenceResult(name=self.name, frames=self._next, targets=self.K, per_frame=list(self._frames),
                           target_frames=list(self._target_frames))
        for f in self._frames:
            r.num_gt += f.num_gt
            r.tp += f.tp
            r.fp += f.fp
            r.fn += f.fn
            r.idsw += f.idsw
            r.covered += f.covered
            r.detected += max(f.detected, 0)
            r.object_switches += f.switches
        if self._dt:
            r.trans_err_cm = float(np.mean(self._dt) * 100.0)
            r.rot_err_deg = float(np.degrees(np.mean(self._dR)))
        r.switched_targets = int(self._switched.sum())
        return r


# -- per split -------------------------------------------------------------------


def _nanmean(values: list[float]) -> float:
    vals = np.asarray([v for v in values if np.isfinite(v)], dtype=np.float64)
    return float(vals.mean()) if vals.size else float("nan")


def summarize_split(results: list[SequenceResult], bootstrap_samples: int = 1000, seed: int = 0) -> dict:
    """The per-split metrics (docs/definitions.md) (without timings) from per-sequence results.

    Returns a dict with mgta, mgta_ci95 [lo, hi], trans_err_cm, rot_err_deg
    (means over sequences that have an error), coverage, detector_recall, num_gt,
    tp, fp, fn, idsw, object_switches, switched_targets (share of target-sequences),
    sequences, frames (all frames, frame 0 included).
    """
    tot = {k: int(sum(getattr(r, k) for r in results)) for k in ("num_gt", "tp", "fp", "fn", "idsw", "covered", "detected")}
    errors = np.array([r.fn + r.fp + r.idsw for r in results], dtype=np.float64)
    gts = np.array([r.num_gt for r in results], dtype=np.float64)
    lo, hi = bootstrap_mgta_ci(errors, gts, bootstrap_samples, seed)
    targets = sum(r.targets for r in results)
    return {
        "mgta": mgta(errors.sum(), gts.sum()),
        "mgta_ci95": [lo, hi],
        "trans_err_cm": _nanmean([r.trans_err_cm for r in results]),
        "rot_err_deg": _nanmean([r.rot_err_deg for r in results]),
        "coverage": _ratio(tot["covered"], tot["num_gt"]),
        "detector_recall": _ratio(tot["detected"], tot["num_gt"]),
        "num_gt": tot["num_gt"],
        "tp": tot["tp"],
        "fp": tot["fp"],
        "fn": tot["fn"],
        "idsw": tot["idsw"],
        "object_switches": int(sum(r.object_switches for r in results)),
        "switched_targets": _ratio(sum(r.switched_targets for r in results), targets),
        "sequences": len(results),
        "frames": int(sum(r.frames for r in results)),
    }
