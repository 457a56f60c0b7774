"""The ``detector_eval`` experiment: a detector's grasps scored against the true object meshes.

Per frame, as graspnetAPI's ``eval_grasp`` / ``eval_scene``:

1. widths clamped to [0, 10 cm]; grasp NMS (3 cm, 30 deg, the project's flip-symmetric distance);
2. each grasp assigned to the object with the nearest surface point; the 10 best per object kept,
   then only those scoring at least the 50th best of that set;
3. each kept grasp judged on its own pose (:func:`.grasp_quality.grasp_quality`: contacts, antipodal
   test, collision with every object and the table); mu, or -1 for a failure;
4. precision@k = #{0 < mu_i <= mu, i in the top k by predicted score} / k for k = 1..50 (the
   denominator stays k when fewer grasps exist), and AP at one mu = the mean over k.

A split's AP is the mean over its frames. The summary holds the keys of docs/definitions.md; per-frame values
go to ``detector_eval_frames.csv`` and the AP at every mu to ``detector_eval.json``.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..conventions import FRICTION_COEFFS, MAX_GRASP_WIDTH
from ..frames import ObjectInfo
from ..geometry import transform_points
from ..grasps import GraspGroup
from .grasp_quality import grasp_quality, object_collision_points

TOP_K = 50
PER_OBJECT = 10


def precision_at_k(mu_sorted: np.ndarray, mus: tuple[float, ...] = FRICTION_COEFFS, top_k: int = TOP_K) -> np.ndarray:
    """(top_k, len(mus)) precision@k of grasp scores (mu or -1) sorted by predicted score, best first.

    graspnetAPI's rule: for k beyond the number of grasps, all grasps count and the denominator is k.
    """
    s = np.asarray(mu_sorted, dtype=np.float64)[:top_k]
    mus_a = np.asarray(mus, dtype=np.float64)
    good = (s[:, None] > 0) & (s[:, None] <= mus_a[None, :] + 1e-9)  # (n, len(mus))
    csum = np.cumsum(good, axis=0) if len(s) else np.zeros((0, len(mus_a)))
    out = np.zeros((top_k, len(mus_a)))
    for k in range(top_k):
        hits = csum[min(k, len(s) - 1)] if len(s) else np.zeros(len(mus_a))
        out[k] = hits / (k + 1)
    return out


def select_for_eval(
    grasps: GraspGroup, objects: Mapping[int, ObjectInfo], poses: Mapping[int, np.ndarray]
) -> GraspGroup:
    """graspnetAPI's pre-selection: clamp widths, NMS, the best PER_OBJECT per nearest object, then
    those scoring at least the TOP_K-th best; returned sorted by predicted score."""
    from scipy.spatial import cKDTree

    if len(grasps) == 0:
        return grasps
    g = grasps.with_columns(widths=np.clip(grasps.widths, 0.0, MAX_GRASP_WIDTH)).nms()
    ids = [int(i) for i in poses if int(i) in objects]
    if not ids:
        return g[:TOP_K]
    clouds = [transform_points(np.asarray(poses[i]), object_collision_points(objects[i])) for i in ids]
    owner = np.concatenate([np.full(len(c), k) for k, c in enumerate(clouds)])
    _, nearest = cKDTree(np.concatenate(clouds)).query(g.translations)
    assigned = owner[nearest]
    keep = []
    for k in range(len(ids)):
        mine = np.nonzero(assigned == k)[0]  # g is sorted by score, so these are too
        keep.append(mine[:PER_OBJECT])
    idx = np.concatenate(keep)
    if idx.size == 0:
        return g[:0]
    sel = g[np.sort(idx)]
    scores = np.sort(sel.scores)[::-1]
    min_score = scores[min(TOP_K, len(scores)) - 1]
    sel = sel[sel.scores >= min_score]
    return sel.sort_by_score()


def frame_precision(
    grasps: GraspGroup, objects: Mapping[int, ObjectInfo], poses: Mapping[int, np.ndarray], camera_pose: np.ndarray
) -> np.ndarray:
    """(TOP_K, len(FRICTION_COEFFS)) precision@k of one frame's detections."""
    sel = select_for_eval(grasps, objects, poses)
    if len(sel) == 0:
        return np.zeros((TOP_K, len(FRICTION_COEFFS)))
    q = grasp_quality(sel, objects, poses, camera_pose)
    return precision_at_k(q.scores)


def _ap_at(prec: np.ndarray, mu: float) -> float:
    j = int(np.argmin(np.abs(np.asarray(FRICTION_COEFFS) - mu)))
    return float(prec[:, j].mean())


def run_detector_eval(cfg: Any, run_dir: Any) -> dict:
    """Run the experiment ``cfg`` (keys experiment, seed, splits, dataset, detector) into ``run_dir``
    (a :class:`tracking_zoo.runs.RunDir`); returns the summary, also written as ``summary.json``."""
    from ..config import build
    from ..progress import track

    dataset = build("dataset", cfg.dataset)
    detector = build("detector", cfg.detector)
    det_name = str(cfg.detector.name)
    splits_out: dict[str, dict] = {}
    details: dict[str, dict] = {}
    rows: list[dict] = []
    for split in list(cfg.splits):
        dataset.prepare(split)
        sequences = dataset.sequences(split)
        precisions, times = [], []
        total = sum(int(s.num_frames) for s in sequences)
        frames_iter = ((seq, frame) for seq in sequences for frame in seq.frames())
        truths: dict[str, Any] = {}
        for seq, frame in track(frames_iter, f"detector_eval {split}", total=total):
            if seq.name not in truths:
                truths = {seq.name: seq.truth()}  # one sequence's truth at a time
            truth = truths[seq.name]
            ft = truth.frames[frame.index]
            poses = {int(i): ft.object_poses[k] for k, i in enumerate(ft.object_ids)}
            t0 = time.perf_counter()
            detections = detector.detect(frame)
            times.append(1000 * (time.perf_counter() - t0))
            prec = frame_precision(detections.grasps, truth.objects, poses, frame.camera_pose)
            precisions.append(prec)
            rows.append({
                "split": split, "sequence": seq.name, "frame": frame.index, "grasps": len(detections.grasps),
                "detector_ms": round(times[-1], 2), "ap_mu04": round(_ap_at(prec, 0.4), 4),
                "ap_mu08": round(_ap_at(prec, 0.8), 4),
            })
        mean_prec = np.mean(precisions, axis=0) if precisions else np.zeros((TOP_K, len(FRICTION_COEFFS)))
        splits_out[split] = {
            "ap_mu04": _ap_at(mean_prec, 0.4),
            "ap_mu08": _ap_at(mean_prec, 0.8),
            "detector_ms_per_frame": float(np.mean(times)) if times else 0.0,
            "frames": len(precisions),
        }
        details[split] = {
            "ap": float(mean_prec.mean()),
            "ap_by_mu": {f"{mu:.1f}": float(mean_prec[:, j].mean()) for j, mu in enumerate(FRICTION_COEFFS)},
            "precision_at_k_mu04": mean_prec[:, FRICTION_COEFFS.index(0.4)].tolist(),
        }
        run_dir.log(
            f"detector_eval {split}: AP0.4 {splits_out[split]['ap_mu04']:.4f} AP0.8 {splits_out[split]['ap_mu08']:.4f} "
            f"over {len(precisions)} frames, {splits_out[split]['detector_ms_per_frame']:.1f} ms/frame"
        )
    summary = {"experiment": str(cfg.experiment), "detector": det_name, "splits": splits_out}
    run_dir.write_csv("detector_eval_frames.csv", rows,
                      columns=["split", "sequence", "frame", "grasps", "detector_ms", "ap_mu04", "ap_mu08"])
    run_dir.write_json("detector_eval.json", {"top_k": TOP_K, "per_object": PER_OBJECT, "splits": details})
    run_dir.write_summary(summary)
    return summary
