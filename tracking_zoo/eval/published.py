"""The published tracking protocol (``eval.protocol=published``), beside the strict one.

The published figures on GraspNet-1Billion are TrackEval CLEAR scores with:

* Match: an output and a truth match when dt <= 10 cm AND the angle of
  ``R_gt R_out^T`` is <= 30 deg, the angle taken as ``acos((clamp(trace, 1, 3) - 1) / 2)``
  (so it saturates at 90 deg); no flip symmetry, no object symmetry. The
  similarity is binary (1 / 0).
* Mapping: re-done every frame by a Hungarian assignment that first keeps the
  pairs of the previous frame (CLEAR's continuity bonus, 1000 x), as
  ``trackeval.metrics.CLEAR.eval_sequence`` does; an ID switch is a truth
  matched to another output than the one it was last matched to.
* Presence: every target is a truth in every frame where its object has a pose,
  frame 0 included (the outputs of frame 0 are the references themselves).
* Aggregation: MOTA = (TP - FP - IDSW) / max(1, TP + FN) per sequence, then the
  unweighted mean over sequences (``mgta_published``).
* Mean errors: each output paired with its own target by id in every frame
  where both exist (no gate, no flip, the full [0, 180] deg angle); mean over
  the grasps of a frame, then over the frames of a sequence, then over sequences.

This module is written here (numpy + scipy) rather than calling trackeval so
that the harness does not depend on it; ``tests/eval/test_published.py``
checks it against ``trackeval`` on random sequences.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..conventions import PUBLISHED_MATCH_ANGLE, PUBLISHED_MATCH_DIST
from ..errors import ConfigError
from ..frames import FrameTruth
from ..geometry import rotation_angle
from ..grasps import GraspGroup
from .bootstrap import bootstrap_mean_ci

PROTOCOLS = ("strict", "published")
#: Summary keys the protocol choice swaps (the headline keys report the chosen protocol).
HEADLINE_KEYS = ("mgta", "mgta_ci95", "trans_err_cm", "rot_err_deg", "num_gt", "tp", "fp", "fn", "idsw")
_CONTINUITY = 1000.0
_EPS = np.finfo("float").eps


def match_angle(R_gt: np.ndarray, R_out: np.ndarray) -> np.ndarray:
    """Published match angle (rad) of broadcastable rotation stacks (..., 3, 3):
    ``acos((clamp(trace(R_gt R_out^T), 1, 3) - 1) / 2)``, in [0, pi / 2]."""
    tr = np.einsum("...ij,...ij->...", R_gt, R_out)  # trace(A B^T)
    return np.arccos((np.clip(tr, 1.0, 3.0) - 1.0) / 2.0)


def similarity(gt_poses: np.ndarray, out_poses: np.ndarray) -> np.ndarray:
    """Binary similarity (G, H) float64 of truths (G, 4, 4) and outputs (H, 4, 4):
    1 where dt <= 10 cm and the match angle <= 30 deg."""
    gt_poses, out_poses = np.asarray(gt_poses, np.float64), np.asarray(out_poses, np.float64)
    if len(gt_poses) == 0 or len(out_poses) == 0:
        return np.zeros((len(gt_poses), len(out_poses)))
    dt = np.linalg.norm(gt_poses[:, None, :3, 3] - out_poses[None, :, :3, 3], axis=-1)
    dR = match_angle(gt_poses[:, None, :3, :3], out_poses[None, :, :3, :3])
    return ((dt <= PUBLISHED_MATCH_DIST) & (dR <= PUBLISHED_MATCH_ANGLE)).astype(np.float64)


@dataclass
class ClearCounts:
    """CLEAR events of one sequence: tp, fp, fn, idsw and num_gt (= tp + fn)."""

    tp: int = 0
    fp: int = 0
    fn: int = 0
    idsw: int = 0

    @property
    def num_gt(self) -> int:
        """Truths counted (tp + fn)."""
        return self.tp + self.fn

    @property
    def mota(self) -> float:
        """(TP - FP - IDSW) / max(1, TP + FN); 0 for a sequence without any truth (TrackEval's value)."""
        if self.num_gt == 0:
            return 0.0
        return (self.tp - self.fp - self.idsw) / max(1, self.num_gt)


class ClearAccumulator:
    """CLEAR-MOT with per-frame re-mapping and continuity, frame by frame.

    ``num_targets``: truth ids are 0..num_targets-1. Call :meth:`add` per frame
    with the present truth ids (G,), the output ids (H,) (both ascending) and
    their similarity (G, H) in [0, 1] (match when >= 0.5).
    """

    def __init__(self, num_targets: int) -> None:
        self.counts = ClearCounts()
        self._last = np.full(num_targets, np.nan)  # output last matched to each truth (ID switches)
        self._prev = np.full(num_targets, np.nan)  # output matched in the previous frame with both sides (continuity)

    def add(self, gt_ids: np.ndarray, out_ids: np.ndarray, sim: np.ndarray) -> list[tuple[int, int]]:
        """Add one frame; returns its matched (truth id, output id) pairs."""
        c = self.counts
        gt_ids, out_ids = np.asarray(gt_ids, np.int64), np.asarray(out_ids, np.int64)
        if len(gt_ids) == 0 or len(out_ids) == 0:
            # A frame with one side empty: every other element is an error and the
            # continuity state is kept (TrackEval does not clear it either).
            c.fp += len(out_ids)
            c.fn += len(gt_ids)
            return []
        sim = np.asarray(sim, np.float64)
        score = _CONTINUITY * (out_ids[None, :] == self._prev[gt_ids][:, None]) + sim
        score[sim < 0.5 - _EPS] = 0.0
        rows, cols = linear_sum_assignment(-score)
        keep = score[rows, cols] > _EPS
        g, h = gt_ids[rows[keep]], out_ids[cols[keep]]
        last = self._last[g]
        c.idsw += int(np.sum(~np.isnan(last) & (last != h)))
        self._last[g] = h
        self._prev[:] = np.nan
        self._prev[g] = h
        c.tp += len(g)
        c.fn += len(gt_ids) - len(g)
        c.fp += len(out_ids) - len(g)
        return [(int(a), int(b)) for a, b in zip(g, h)]


@dataclass
class PublishedResult:
    """One sequence under the published protocol: its CLEAR counts, MOTA and mean errors
    (cm / deg; NaN when no output was ever paired with its target)."""

    name: str
    counts: ClearCounts = field(default_factory=ClearCounts)
    trans_err_cm: float = float("nan")
    rot_err_deg: float = float("nan")

    @property
    def mgta(self) -> float:
        """The sequence's MOTA."""
        return self.counts.mota


def published_presence(truth_frame: FrameTruth, target_objects: np.ndarray) -> np.ndarray:
    """(K,) bool: target k is present when its object has a pose in this frame."""
    return np.isin(np.asarray(target_objects, np.int64), np.asarray(truth_frame.object_ids, np.int64))


class PublishedSequence:
    """Accumulates the published protocol over one sequence, frame by frame from frame 0.

    ``target_objects`` (K,): the object id of each target (frame 0's targets).
    """

    def __init__(self, target_objects: np.ndarray, name: str = "") -> None:
        self.name = name
        self.target_objects = np.asarray(target_objects, np.int64)
        self._clear = ClearAccumulator(len(self.target_objects))
        self._frame_dt: list[float] = []
        self._frame_dR: list[float] = []

    def add(self, truth_frame: FrameTruth, outputs: GraspGroup) -> None:
        """Add the next frame: its ground truth and the outputs (track ids = targets; frame 0: the references)."""
        present = published_presence(truth_frame, self.target_objects)
        self.add_arrays(np.nonzero(present)[0], truth_frame.targets.poses[present], outputs.track_ids, outputs.poses)

    def add_arrays(self, gt_ids: np.ndarray, gt_poses: np.ndarray, out_ids: np.ndarray, out_poses: np.ndarray) -> None:
        """Add the next frame from arrays: present target ids (G,), their poses (G, 4, 4),
        output track ids (H,) and poses (H, 4, 4), in any order."""
        gi, oi = np.argsort(gt_ids, kind="stable"), np.argsort(out_ids, kind="stable")
        gt_ids, gt_poses = np.asarray(gt_ids, np.int64)[gi], np.asarray(gt_poses, np.float64).reshape(-1, 4, 4)[gi]
        out_ids, out_poses = np.asarray(out_ids, np.int64)[oi], np.asarray(out_poses, np.float64).reshape(-1, 4, 4)[oi]
        self._clear.add(gt_ids, out_ids, similarity(gt_poses, out_poses))
        both, ig, io = np.intersect1d(gt_ids, out_ids, return_indices=True)
        if both.size:
            g, o = gt_poses[ig], out_poses[io]
            self._frame_dt.append(float(np.linalg.norm(g[:, :3, 3] - o[:, :3, 3], axis=-1).mean()))
            R = np.einsum("nji,njk->nik", g[:, :3, :3], o[:, :3, :3])  # R_gt^-1 R_out
            self._frame_dR.append(float(np.degrees(rotation_angle(R)).mean()))

    def result(self) -> PublishedResult:
        """The sequence's totals so far."""
        r = PublishedResult(self.name, ClearCounts(**vars(self._clear.counts)))
        if self._frame_dt:
            r.trans_err_cm = float(np.mean(self._frame_dt) * 100.0)
            r.rot_err_deg = float(np.mean(self._frame_dR))
        return r


def _nanmean(values: list[float]) -> float:
    vals = np.asarray([v for v in values if np.isfinite(v)], dtype=np.float64)
    return float(vals.mean()) if vals.size else float("nan")


def summarize_published(results: list[PublishedResult], bootstrap_samples: int = 1000, seed: int = 0) -> dict:
    """Published per-split figures: ``mgta_published`` (mean of per-sequence MOTA),
    ``mgta_published_ci95`` [lo, hi] (bootstrap over sequences), ``trans_err_cm_published``,
    ``rot_err_deg_published`` (means over sequences) and the summed counts
    ``num_gt_published``, ``tp_published``, ``fp_published``, ``fn_published``, ``idsw_published``."""
    motas = np.array([r.mgta for r in results], dtype=np.float64)
    mean = float(motas.mean()) if motas.size else float("nan")
    lo, hi = bootstrap_mean_ci(motas, bootstrap_samples, seed)
    out = {
        "mgta_published": mean,
        "mgta_published_ci95": [lo, hi],
        "trans_err_cm_published": _nanmean([r.trans_err_cm for r in results]),
        "rot_err_deg_published": _nanmean([r.rot_err_deg for r in results]),
    }
    for key in ("num_gt", "tp", "fp", "fn", "idsw"):
        out[f"{key}_published"] = int(sum(getattr(r.counts, key) for r in results))
    return out


def check_protocol(protocol: str) -> str:
    """``protocol`` if it is one of :data:`PROTOCOLS`, else ConfigError naming ``eval.protocol``."""
    if protocol not in PROTOCOLS:
        raise ConfigError(f"eval.protocol must be one of {', '.join(PROTOCOLS)}; got '{protocol}'")
    return protocol


def select_protocol(split_summary: dict, protocol: str) -> dict:
    """The split summary with its headline keys (:data:`HEADLINE_KEYS`) reporting ``protocol``.

    Takes a summary holding the strict keys and the ``*_published`` ones. For
    ``published`` the strict values move to ``*_strict`` keys and the headline
    keys take the published values (``mgta_published`` and the other published
    keys stay). Adds ``"protocol"``. Returns a new dict.
    """
    out = dict(split_summary)
    out["protocol"] = check_protocol(protocol)
    if protocol == "published":
        for key in HEADLINE_KEYS:
            out[protocol_key(key, "strict")] = out[key]
            out[key] = out[protocol_key(key, "published")]
    return out


def protocol_key(key: str, protocol: str) -> str:
    """The summary key of headline ``key`` under ``protocol``: ``mgta`` -> ``mgta_published``,
    ``mgta_ci95`` -> ``mgta_published_ci95``, ``tp`` -> ``tp_published`` (``_strict`` likewise)."""
    if key.startswith("mgta"):
        return "mgta_" + protocol + key[len("mgta"):]
    return f"{key}_{protocol}"
