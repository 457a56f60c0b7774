"""Detector recall (docs/definitions.md) on a sample of moving_synth splits, by object family.

    python benchmarks/bench_detector_recall.py SPLIT [SPLIT ...] [--config configs/experiment/table1.yaml]
        [--detectors NAME ...] [--ms M ...] [--sequences 10] [--frames 1,13,26,39] [--prefixes 512,1024]
        [--markdown] [key=value ...]

The words with ``=`` are overrides of ``--config`` (for instance ``detector.side_normals=false``),
the others the splits. Each of ``--detectors`` (default: the config's) runs with each of ``--ms``
(M, default: the config's) on the first ``--sequences`` sequences of each split (only those are
generated), at the ``--frames`` indices. Detections are computed live (no cache). Prints, per
detector, M and split, the recall over the present target-frames, per object family, the
detector's CPU ms/frame (median) and how many objects carry at least one grasp per frame (mean);
with ``--markdown`` also one Markdown table of the recalls (a row per detector and M, a column
per split, headed with its number of present target-frames).
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

import numpy as np


def recall(cfg, split: str, sequences: int, wanted: list[int], prefixes: list[int]) -> dict:
    """Recall of ``cfg``'s detector on the first ``sequences`` of ``split`` at frames ``wanted``:
    ``{"hits": {family: [hits, present]}, "prefix_hits": {P: [hits, present]}, "cpu_ms": [...],
    "carrying": [...]}``."""
    from tracking_zoo.config import build
    from tracking_zoo.eval.metrics import any_admissible, object_under

    dataset = build("dataset", cfg.dataset)
    detector = build("detector", cfg.detector)
    hits: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    prefix_hits = {p: [0, 0] for p in prefixes}
    cpu_ms, carrying = [], []
    for seq in dataset.sequences(split)[:sequences]:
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
                poses = truth.target_poses(frame.index, int(k))
                hit = any_admissible(poses, g.translations, g.rotation_matrices)
                hits[family][0] += int(hit)
                hits[family][1] += 1
                for p in prefixes:
                    gp = g[:p]
                    prefix_hits[p][0] += int(any_admissible(poses, gp.translations, gp.rotation_matrices))
                    prefix_hits[p][1] += 1
    return {"hits": dict(hits), "prefix_hits": prefix_hits, "cpu_ms": cpu_ms, "carrying": carrying}


def total(result: dict) -> tuple[int, int]:
    """(hits, present target-frames) of a :func:`recall` result over every family."""
    h, n = np.sum(list(result["hits"].values()), axis=0) if result["hits"] else (0, 0)
    return int(h), int(n)


def markdown(results: dict[tuple[str, int], dict[str, dict]], splits: list[str]) -> str:
    """``{(detector, M): {split: recall result}}`` as a Markdown table."""
    first = next(iter(results.values()))
    head = [f"{s} ({total(first[s])[1]} target-frames)" for s in splits]
    lines = ["| detector | M | " + " | ".join(head) + " |", "|---|---|" + "---|" * len(splits)]
    for (name, m), by_split in results.items():
        cells = [f"{h / max(n, 1):.3f}" for h, n in (total(by_split[s]) for s in splits)]
        lines.append(f"| {name} | {m} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("words", nargs="+", metavar="SPLIT|key=value", help="splits, then overrides of --config")
    ap.add_argument("--config", default="configs/experiment/table1.yaml")
    ap.add_argument("--detectors", nargs="+", default=None, help="detector names (default: the config's)")
    ap.add_argument("--ms", nargs="+", type=int, default=None, help="M values (default: the config's num_grasps)")
    ap.add_argument("--sequences", type=int, default=10, help="the first N sequences of each split")
    ap.add_argument("--frames", default="1,13,26,39", help="frame indices per sequence (comma-separated)")
    ap.add_argument("--prefixes", default="", help="also the recall of the best P grasps, for each P (comma-separated; "
                    "the same as M = P for a detector whose M grasps are the best M of a fixed candidate set)")
    ap.add_argument("--markdown", action="store_true", help="also print the recalls as one Markdown table")
    args = ap.parse_args()
    splits = [w for w in args.words if "=" not in w]
    overrides = [w for w in args.words if "=" in w]
    if not splits:
        ap.error("name at least one split")
    prefixes = [int(p) for p in args.prefixes.split(",") if p]
    wanted = [int(j) for j in args.frames.split(",")]

    from tracking_zoo.config import compose

    base = [f"splits=[{','.join(splits)}]"] + [f"dataset.splits.{s}.sequences={args.sequences}" for s in splits]
    cfg = compose(args.config, base + overrides)
    detectors = args.detectors or [str(cfg.detector.name)]
    ms = args.ms or [int(cfg.detector.num_grasps)]
    results: dict[tuple[str, int], dict[str, dict]] = {}
    for name in detectors:
        for m in ms:
            cfg = compose(args.config, base + [f"detector.name={name}", f"detector.num_grasps={m}"] + overrides)
            for split in splits:
                r = recall(cfg, split, args.sequences, wanted, prefixes)
                results.setdefault((name, m), {})[split] = r
                h, n = total(r)
                print(f"{name} M={m} {split}: recall {h / max(n, 1):.3f} over {n} present target-frames; "
                      f"detector CPU {np.median(r['cpu_ms']):.0f} ms/frame; objects with grasps per frame "
                      f"{np.mean(r['carrying']):.2f}", flush=True)
                print("  by family: " + ", ".join(f"{k} {v[0] / v[1]:.2f} ({v[1]})" for k, v in sorted(r["hits"].items())))
                for p, (hp, n_p) in r["prefix_hits"].items():
                    print(f"  best {p}: recall {hp / max(n_p, 1):.3f}")
    if args.markdown:
        print(markdown(results, splits))


if __name__ == "__main__":
    main()
