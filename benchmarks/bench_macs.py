"""The floor under a learned plugin's frame: its multiply-adds, and this CPU's matrix-product rate.

Usage: .venv/bin/python benchmarks/bench_macs.py [--ms 1024] [--targets 10] [--threads 1 2]
                                                  [--detectors graspnet contact_graspnet] [--no-gnn]

Counts the multiply-adds of one frame with torch's ``FlopCounterMode`` (matrix products,
convolutions and attention; elementwise work, k-d trees and sampling are not counted, so the
figure is a lower bound): gnn's ``update`` for the hybrid and for the paper's pick pipeline (the
``table1`` sweep's ``paper_pick`` options) on ``bench_gnn.py``'s frames, and each named detector's
``detect`` at ``num_grasps`` = M on the same frames. It then times a large float32 matrix product
on each thread count (the best of several, so the core's rate, not the load's) and prints, per
plugin, the milliseconds its counted work needs at that rate: no implementation that keeps the
same network and inputs can run its frame faster on this CPU. The last line is the JSON report.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

PICK = {"pipeline": "pick", "pick.match_to": "follow", "refiner.kind": "geometry", "pick.lost_threshold": -1e9}


def gemm_rate(threads: int, size: int = 1024, repeats: int = 5) -> float:
    """Multiply-adds per second (G) of torch's float32 (size x size) @ (size x size) on ``threads``
    threads: the best of ``repeats`` after two warm-up products."""
    import torch

    torch.set_num_threads(threads)
    a, b = torch.randn(size, size), torch.randn(size, size)
    for _ in range(2):
        a @ b
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        a @ b
        best = min(best, time.perf_counter() - t0)
    return size**3 / best / 1e9


def count_macs(fn) -> float:
    """Multiply-adds (G) that torch counts while ``fn()`` runs."""
    from torch.utils.flop_counter import FlopCounterMode

    with FlopCounterMode(display=False) as counter:
        fn()
    return counter.get_total_flops() / 2 / 1e9


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ms", type=int, default=1024, help="detections per frame (M)")
    ap.add_argument("--targets", type=int, default=10)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--detectors", nargs="*", default=["graspnet", "contact_graspnet"])
    ap.add_argument("--no-gnn", action="store_true", help="count the detectors only")
    ap.add_argument("--checkpoint", default=None, help='gnn weights ("" = random weights of the default sizes)')
    args = ap.parse_args()
    import torch
    from omegaconf import OmegaConf

    from bench_gnn import synth_frames
    from tracking_zoo.config import build
    from tz_gnn import GnnTracker, TrackerConfig

    torch.set_num_threads(1)
    frames, dets = synth_frames(3, args.ms)
    targets = dets[0].grasps[np.arange(args.targets)].with_columns(track_ids=np.arange(args.targets))
    macs: dict[str, float] = {}
    if not args.no_gnn:
        ckpt = {} if args.checkpoint is None else {"checkpoint": args.checkpoint}
        for name, options in (("gnn hybrid", {}), ("gnn pick", PICK)):
            tracker = GnnTracker(TrackerConfig(**ckpt).with_options(dict(options, num_threads=1)))
            tracker.reset(frames[0], dets[0], targets)
            tracker.update(frames[1], dets[1])  # the first update does once-per-sequence work
            macs[name] = count_macs(lambda: tracker.update(frames[2], dets[2]))
    for name in args.detectors:
        detector = build("detector", OmegaConf.create({"name": name, "num_grasps": args.ms}))
        detector.detect(frames[0])
        macs[name] = count_macs(lambda: detector.detect(frames[1]))
    rates = {t: gemm_rate(t) for t in args.threads}
    for t, rate in rates.items():
        print(f"{t} thread(s): {rate:.1f} G multiply-adds/s (float32 1024^3 product, best of 5)")
    for name, g in macs.items():
        floors = ", ".join(f"{1000 * g / rate:.0f} ms on {t} thread(s)" for t, rate in rates.items())
        print(f"{name}: {g:.2f} G multiply-adds per frame (M={args.ms}); at that rate at least {floors}")
    print(json.dumps({"ms": args.ms, "targets": args.targets, "points": int(len(frames[1].points)),
                      "loadavg": os.getloadavg(), "gemm_gmacs_per_s": {str(t): r for t, r in rates.items()},
                      "gmacs_per_frame": macs,
                      "floor_ms": {name: {str(t): 1000 * g / r for t, r in rates.items()} for name, g in macs.items()}}))


if __name__ == "__main__":
    main()
