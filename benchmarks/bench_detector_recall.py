"""Detector recall (docs/definitions.md) on a sample of a moving_synth split, by object family.

    python benchmarks/bench_detector_recall.py similar [--sequences 10] [--frames 1,13,26,39] [--prefixes 512,1024] [key=value ...]

The overrides go to ``configs/experiment/table1.yaml`` (for instance ``detector.side_normals=false``
or ``detector.name=graspnet``). Detections are computed live (no cache). Prints the recall over the
present target-frames, per object family, the detector's CPU ms/frame (median) and how many
objects carry at least one grasp per frame (mean).
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("split")
    ap.add_argument("--sequences", type=int, default=10)
    ap.add_argument("--frames", default="1,13,26,39", help="frame indices per sequence (comma-separated)")
    ap.add_argument("--prefixes", default="", help="also the recall of the best P grasps, for each P (comma-separated; "
                    "the same as M = P for a detector whose M grasps are the best M of a fixed candidate set)")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    prefixes = [int(p) for p in args.prefixes.split(",") if p]
    prefix_hits = {p: [0, 0] for p in prefixes}

    from tracking_zoo.config import build, compose
    from tracking_zoo.eval.metrics import any_admissible, object_under

    cfg = compose("configs/experiment/table1.yaml", [f"splits=[{args.split}]"] + args.overrides)
    dataset = build("dataset", cfg.dataset)
    detector = build("detector", cfg.detector)
    wanted = [int(j) for j in args.frames.split(",")]
    hits: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    cpu_ms, carrying = [], []
    for seq in dataset.sequences(args.split)[: args.sequences]:
        truth = seq.truth()
        for frame in seq.frames():
            if frame.index not in wanted:
                continue
            t0 = time.process_time()
            g = detector.detect(frame).grasps
            cpu_ms.append(1000 * (time.process_time() - t0))
            ft = truth.frames[frame.index]
            carrying.append(len(set(object_under(frame.points, ft.point_object_ids, g).tolist()) - {0}))
            for k in np.nonzero(ft.presence)[0]:
                family = truth.objects[int(ft.targets.object_ids[k])].name.rsplit("_", 1)[0]
                hit = any_admissible(truth.target_poses(frame.index, int(k)), g.translations, g.rotation_matrices)
                hits[family][0] += int(hit)
                hits[family][1] += 1
                for p in prefixes:
                    gp = g[:p]
                    prefix_hits[p][0] += int(any_admissible(truth.target_poses(frame.index, int(k)), gp.translations,
                                                            gp.rotation_matrices))
                    prefix_hits[p][1] += 1
    total = np.sum([v for v in hits.values()], axis=0)
    print(f"{args.split}: recall {total[0] / max(total[1], 1):.3f} over {total[1]} present target-frames; "
          f"detector CPU {np.median(cpu_ms):.0f} ms/frame; objects with grasps per frame {np.mean(carrying):.2f}")
    print("  by family: " + ", ".join(f"{k} {v[0] / v[1]:.2f} ({v[1]})" for k, v in sorted(hits.items())))
    for p, (h, n) in prefix_hits.items():
        print(f"  best {p}: recall {h / max(n, 1):.3f}")


if __name__ == "__main__":
    main()
