"""Choosing the lost threshold on moving_synth's ``val`` split (never on a reported split).

``python -m tz_gnn.val [--sequences N] [--write]`` runs the gnn tracker with no
lost state on val sequences (detections from the experiment's detector, shared
with ``tz run`` through the detection cache), and for every present
target-frame records the best correspondence score and whether the pick is the
same grasp as the ground truth (3 cm / 30 deg, over the object's symmetry). The
threshold that minimises FN + FP over those target-frames (the MGTA terms, IDSW
aside) is printed; ``--write`` stores it and the figures in the shipped
checkpoint's manifest. Ground truth is used here, outside the tracker, only as
the harness uses it: to score outputs.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from tracking_zoo.conventions import SAME_GRASP_ANGLE, SAME_GRASP_DIST
from tracking_zoo.geometry import grasp_distance

NEVER = 1e9  # a lost threshold no correspondence score reaches (val found no profitable one)


def collect(cfg, sequences: int | None = None) -> tuple[np.ndarray, np.ndarray, int]:
    """(scores (F,), correct (F,) bool, absent-count) over present target-frames of the val split."""
    from tracking_zoo import registry
    from tracking_zoo.config import build
    from tracking_zoo.eval.detection_cache import DetectionCache

    dataset = build("dataset", cfg.dataset)
    data_dir = dataset.prepare("val")
    seqs = dataset.sequences("val")[:sequences]
    cache = DetectionCache.for_split(cfg.detector, cfg.dataset, "val", data_dir)  # tz run's, so shared with it
    detector = None
    tracker = build("tracker", cfg.tracker)
    scores, correct, absent, recall = [], [], 0, []
    for seq in seqs:
        frames = list(seq.frames())
        cached = cache.load(seq.name, len(frames))
        if cached is None:
            detector = detector or build("detector", cfg.detector)
            import time

            dets, ms = [], []
            for f in frames:
                t0 = time.perf_counter()
                dets.append(detector.detect(f))
                ms.append(1000 * (time.perf_counter() - t0))
            cache.save(seq.name, dets, ms)
        else:
            dets = cached[0]
        truth = seq.truth()
        refs = seq.references
        tracker.reset(frames[0], dets[0], refs)
        for j in range(1, len(frames)):
            out = tracker.update(frames[j], dets[j])
            best = tracker.last_scores
            pos = {int(k): i for i, k in enumerate(out.track_ids)}
            for k, tid in enumerate(refs.track_ids):
                if not truth.frames[j].presence[k]:
                    absent += 1
                    continue
                if int(tid) not in pos:
                    continue
                i = pos[int(tid)]
                G = truth.target_poses(j, k)
                g = dets[j].grasps
                adm = False
                for s in range(len(G)):
                    dts, dRs = grasp_distance(g.translations, g.rotation_matrices, G[s, :3, 3], G[s, :3, :3])
                    adm = adm or bool(np.any((dts <= SAME_GRASP_DIST) & (dRs <= SAME_GRASP_ANGLE)))
                recall.append(adm)
                dt, dR = grasp_distance(out.translations[i], out.rotation_matrices[i], G[:, :3, 3], G[:, :3, :3])
                scores.append(best[k])
                correct.append(bool(np.any((dt <= SAME_GRASP_DIST) & (dR <= SAME_GRASP_ANGLE))))
    del registry
    collect.detector_recall = float(np.mean(recall)) if recall else 0.0
    return np.asarray(scores), np.asarray(correct, bool), absent


def choose(scores: np.ndarray, correct: np.ndarray) -> dict:
    """The threshold minimising FN + FP over present target-frames, with the figures at it."""
    n = len(scores)
    best = {"threshold": float("-inf"), "errors": n + int((~correct).sum())}
    for th in np.unique(np.concatenate([scores, [np.inf]])):
        out = scores >= th
        errors = int((~(out & correct)).sum() + (out & ~correct).sum())
        if errors < best["errors"]:
            best = {"threshold": float(th), "errors": errors}
    out = scores >= best["threshold"]
    best.update({
        "target_frames": n,
        "top1_within_gate": float(correct.mean()) if n else 0.0,
        "mgta_proxy": 1.0 - best["errors"] / max(n, 1),
        "coverage": float(out.mean()) if n else 0.0,
    })
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description="choose the gnn lost threshold on moving_synth val")
    ap.add_argument("--config", default="configs/experiment/quickstart.yaml")
    ap.add_argument("--sequences", type=int, default=None)
    ap.add_argument("--write", action="store_true", help="store the result in the shipped checkpoint's manifest")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    from tracking_zoo.config import compose

    # the paper's pipeline, never lost: every pick and its score is recorded
    cfg = compose(args.config, ["splits=[val]", "tracker.name=gnn", "tracker.pipeline=pick", "tracker.pick.lost_threshold=-1e9",
                                *args.overrides])
    scores, correct, absent = collect(cfg, args.sequences)
    res = choose(scores, correct)
    res["sequences"] = args.sequences
    res["detector_recall"] = collect.detector_recall
    order = np.argsort(-scores)
    for q in (0.1, 0.3):
        top = order[: max(1, int(q * len(order)))]
        res[f"precision_top{int(q * 100)}"] = float(correct[top].mean()) if len(top) else 0.0
    res["overrides"] = args.overrides
    if args.write:
        from .checkpoint import update_manifest
        from tracking_zoo.paths import resolve_path

        # JSON has no infinity: "never output" is stored as a threshold no score reaches
        th = res["threshold"] if np.isfinite(res["threshold"]) else NEVER
        res["threshold"] = th
        update_manifest(resolve_path(str(cfg.tracker.checkpoint)), lost_threshold=th, val={"moving_synth_val": res})
    print(json.dumps({k: (v if not isinstance(v, float) or np.isfinite(v) else str(v)) for k, v in res.items()}))


if __name__ == "__main__":
    main()
