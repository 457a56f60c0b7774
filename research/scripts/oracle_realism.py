"""How a detector's grasps compare with the labels, for setting the oracle's ``realistic`` preset.

    python research/scripts/oracle_realism.py [--config configs/experiment/table1_gnn_contact_graspnet.yaml]
        [--split val] [--sequences 3] [--oracle preset=clean noise_t=0.005 ...] [--out figures.json]

Per frame of the first ``--sequences`` sequences of the split, the detector's grasps (through the
detection cache that ``tz run`` shares) or, with ``--oracle``, the oracle's under those options,
against every annotated label of the frame's objects as posed (tz_oracle's labels, no visibility
or collision filter):

- ``detector_recall``: the share of present target-frames with an admissible detection (3 cm / 30 deg),
  the harness's own figure;
- ``false_share``: the share of detections admissible to no label of any object;
- ``dt_cm`` / ``dR_deg``: the median distance of the other detections to their nearest label
  (smallest dt / 3 cm + dR / 30 deg), which the oracle's pose noise is matched on;
- ``count``: detections per frame.

Ground truth is read here, by the analysis; the detector under test never sees it.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from tracking_zoo.config import build, compose
from tracking_zoo.conventions import SAME_GRASP_ANGLE, SAME_GRASP_DIST
from tracking_zoo.eval.detection_cache import DetectionCache
from tracking_zoo.eval.metrics import any_admissible
from tracking_zoo.eval.runner import detector_call
from tracking_zoo.geometry import grasp_rotation_distance
from tracking_zoo.grasps import ROT, TRANS
from tracking_zoo.timing import timed

#: Labels per object kept for the nearest-label search (a random subset: the full set is ~10^5).
LABELS_PER_OBJECT = 20000


def frame_labels(truth_frame, objects, rng) -> tuple[np.ndarray, np.ndarray]:
    """Every object's labels (a random LABELS_PER_OBJECT of each) posed in the frame: t (L, 3), R (L, 3, 3)."""
    from tz_oracle.labels import object_labels

    ts, Rs = [], []
    for k, oid in enumerate(int(o) for o in truth_frame.object_ids):
        g = object_labels(objects[oid], 300, 300, 0.0).grasps
        g = g[rng.permutation(len(g))[:LABELS_PER_OBJECT]]
        T = truth_frame.object_poses[k]
        ts.append(g[:, TRANS] @ T[:3, :3].T + T[:3, 3])
        Rs.append(np.einsum("ij,njk->nik", T[:3, :3], g[:, ROT].reshape(-1, 3, 3)))
    return np.concatenate(ts), np.concatenate(Rs)


def nearest_label(t: np.ndarray, R: np.ndarray, lt: np.ndarray, lR: np.ndarray, tree: cKDTree):
    """For detections (t (M, 3), R (M, 3, 3)): admissible to some label (M,) bool, and dt (m), dR (rad)
    to the admissible label of smallest cost (nan where none)."""
    adm = np.zeros(len(t), bool)
    dt_best = np.full(len(t), np.nan)
    dR_best = np.full(len(t), np.nan)
    for m, near in enumerate(tree.query_ball_point(t, SAME_GRASP_DIST)):
        if not near:
            continue
        near = np.asarray(near)
        dt = np.linalg.norm(lt[near] - t[m], axis=1)
        dR = grasp_rotation_distance(lR[near], R[m][None])
        ok = dR <= SAME_GRASP_ANGLE
        if ok.any():
            cost = np.where(ok, dt / SAME_GRASP_DIST + dR / SAME_GRASP_ANGLE, np.inf)
            i = int(np.argmin(cost))
            adm[m], dt_best[m], dR_best[m] = True, dt[i], dR[i]
    return adm, dt_best, dR_best


def measure(cfg, split: str, sequences: int, oracle: list[str] | None) -> dict:
    """The figures of the module docstring for the config's detector (or the oracle) on the split's first sequences."""
    dataset = build("dataset", cfg.dataset)
    data_dir = dataset.prepare(split)
    seqs = dataset.sequences(split)[:sequences]
    if oracle is not None:
        ocfg = compose("configs/experiment/table1_public.yaml", [f"detector.{o}" for o in oracle])
        det_block, cache = ocfg.detector, None
    else:
        det_block = cfg.detector
        cache = DetectionCache.for_split(det_block, cfg.dataset, split, data_dir)
    detector = None
    rng = np.random.default_rng(0)
    recall_hits, false_n, count, dts, dRs = [], 0, 0, [], []
    for seq in seqs:
        truth = seq.truth()
        hit = cache.load(seq.name, seq.num_frames) if cache is not None else None
        computed, ms = [], []
        for j, frame in enumerate(seq.frames()):
            if hit is not None:
                dets = hit[0][j]
            else:
                if detector is None:
                    detector = build("detector", det_block)
                    detector_call(detector, truth, j)(frame)  # untimed first call, as the runner does
                dets, took = timed(detector_call(detector, truth, j), frame)
                computed.append(dets)
                ms.append(took)
            g = dets.grasps
            ft = truth.frames[j]
            for k in np.nonzero(ft.presence)[0]:
                recall_hits.append(any_admissible(truth.target_poses(j, int(k)), g.translations, g.rotation_matrices))
            lt, lR = frame_labels(ft, truth.objects, rng)
            adm, dt, dR = nearest_label(g.translations, g.rotation_matrices, lt, lR, cKDTree(lt))
            false_n += int((~adm).sum())
            count += len(g)
            dts.extend(dt[adm])
            dRs.extend(dR[adm])
        if cache is not None and hit is None:
            cache.save(seq.name, computed, ms)  # shared with tz run
    frames = sum(s.num_frames for s in seqs)
    return {
        "split": split, "sequences": len(seqs), "frames": frames,
        "detector": "oracle " + " ".join(oracle) if oracle is not None else str(cfg.detector.name),
        "detector_recall": float(np.mean(recall_hits)), "false_share": false_n / max(count, 1),
        "dt_cm": float(np.median(dts) * 100), "dR_deg": float(np.degrees(np.median(dRs))),
        "count": count / frames,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default="configs/experiment/table1_gnn_contact_graspnet.yaml")
    p.add_argument("--split", default="val")
    p.add_argument("--sequences", type=int, default=3)
    p.add_argument("--oracle", nargs="*", default=None, metavar="KEY=VALUE",
                   help="measure the oracle with these detector options instead of the config's detector")
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    cfg = compose(args.config)
    fig = measure(cfg, args.split, args.sequences, args.oracle)
    print(json.dumps(fig))
    if args.out is not None:
        args.out.write_text(json.dumps(fig, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
