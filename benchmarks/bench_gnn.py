"""Tracker time per frame of the gnn tracker at M = 512 / 1024 / 2048 detections.

Usage: .venv/bin/python benchmarks/bench_gnn.py [--threads 1] [--frames 8] [--targets 10] [--paper-sizes]
                                                 [--baseline pose6d] [--detector graspnet] [-- key=value ...]
Measures ``tz_gnn/defaults.yaml`` (the default configuration) with tracker
key=value overrides (e.g. ``pipeline=pick``), and in the same loop, frame by frame on the same
frames and detections, a baseline tracker (``--baseline``, its default config; ``none`` to skip),
so that the ratio of the two holds on a loaded machine where the absolute times do not.
Frames and detections come from the plugin's own scene generator (tz_gnn.synth), or with
``--detector`` from that registered detector at ``num_grasps`` = M on the same frames (needed for
``features=detector``: e.g. ``--detector graspnet`` with the overrides of
configs/tracker/gnn_graspnet.yaml); only ``update`` is timed (the reference features are computed once in ``reset``).
Prints one line per M (wall time and process CPU time; with one thread the CPU
time is what the frame costs on an otherwise idle core) and the load average
(the machine is shared, so wall times under load are upper bounds).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np


def dotted(block: dict, prefix: str = "") -> dict:
    """A nested tracker block as ``TrackerConfig.with_options`` takes it: {dotted key: value} (``model``
    stays one dict, the architecture)."""
    out = {}
    for key, value in block.items():
        nested = isinstance(value, dict) and not (prefix == "" and key == "model")
        out.update(dotted(value, f"{prefix}{key}.") if nested else {f"{prefix}{key}": value})
    return out


def synth_frames(count: int, m: int) -> tuple[list, list]:
    """(``count`` Frames, their Detections of ``m`` grasps each) of one window of the gnn plugin's
    scene generator (tz_gnn.synth), seeded by ``m`` so that every script sees the same frames."""
    from tracking_zoo import Detections, Frame, GraspGroup
    from tz_gnn.synth import FOCAL, IMAGE_H, IMAGE_W, WindowGenerator

    K = np.array([[FOCAL, 0, IMAGE_W / 2], [0, FOCAL, IMAGE_H / 2], [0, 0, 1.0]])
    win = WindowGenerator(count, m).window(np.random.default_rng(m))
    frames = [Frame(f.points, f.colors, float(i), K, f.camera_pose, (IMAGE_W, IMAGE_H), i) for i, f in enumerate(win)]
    return frames, [Detections(GraspGroup.from_parts(f.grasp_R, f.grasp_t)) for f in win]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--baseline", default="pose6d", help="a registered tracker timed beside gnn ('none': no baseline)")
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--targets", type=int, default=10)
    ap.add_argument("--ms", type=int, nargs="+", default=[512, 1024, 2048])
    ap.add_argument("--paper-sizes", action="store_true", help="the paper's sizes with random weights")
    ap.add_argument("--no-refine", action="store_true")
    ap.add_argument("--checkpoint", default=None, help='weights to load ("" = random weights of the default sizes)')
    ap.add_argument("--detector", default=None, help="detections from this registered detector (untimed) instead of the generator's grasps")
    ap.add_argument("overrides", nargs="*", help="tracker keys, key=value")
    args = ap.parse_args()
    from omegaconf import OmegaConf

    from tracking_zoo.config import load_file

    block = load_file("tracker:gnn").tracker
    block = OmegaConf.to_container(OmegaConf.merge(block, OmegaConf.from_dotlist(args.overrides)))
    block.pop("name", None)
    block = dotted(block)

    import torch

    from tz_gnn import GnnTracker, ModelConfig, TrackerConfig

    torch.set_num_threads(args.threads)
    model = ModelConfig(**block.pop("model", {}))
    ckpt = block.pop("checkpoint", TrackerConfig().checkpoint) if args.checkpoint is None else args.checkpoint
    if args.paper_sizes:
        model = ModelConfig(part_dim=256, model_dim=256, rounds=4, crop_samples=256, temporal_dim=512,
                            temporal_layers=12, temporal_heads=8, window=5)
        ckpt = ""
    if args.no_refine:
        block["refine"] = False
    block.update(num_threads=args.threads)
    if block.get("pipeline") == "pick":
        block["pick.lost_threshold"] = -1e9  # never lost: every target is output
    from tracking_zoo.config import build

    base = None if args.baseline == "none" else OmegaConf.create({"name": args.baseline})
    results = {}
    for M in args.ms:
        frames, dets = synth_frames(args.frames + 1, M)
        if args.detector:
            det = build("detector", OmegaConf.create({"name": args.detector, "num_grasps": M}))
            dets = [det.detect(f) for f in frames]
        trk = GnnTracker(TrackerConfig(checkpoint=ckpt, model=model).with_options(block))
        other = None if base is None else build("tracker", base)
        targets = dets[0].grasps[np.arange(args.targets)].with_columns(track_ids=np.arange(args.targets))
        for t in (trk, other):
            if t is not None:
                t.reset(frames[0], dets[0], targets)
        times, cpu, btimes, bcpu = [], [], [], []
        for f, d in zip(frames[1:], dets[1:]):
            t0, c0 = time.perf_counter(), time.process_time()
            trk.update(f, d)
            times.append(1000 * (time.perf_counter() - t0))
            cpu.append(1000 * (time.process_time() - c0))
            if other is not None:
                t0, c0 = time.perf_counter(), time.process_time()
                other.update(f, d)
                btimes.append(1000 * (time.perf_counter() - t0))
                bcpu.append(1000 * (time.process_time() - c0))
        results[M] = {"median_ms": float(np.median(times)), "mean_ms": float(np.mean(times)),
                      "median_cpu_ms": float(np.median(cpu)), "frames": len(times)}
        line = (f"M={M}: median {np.median(times):.0f} ms/frame wall, {np.median(cpu):.0f} ms CPU "
                f"(mean wall {np.mean(times):.0f} ms, {len(times)} frames)")
        if btimes:
            ratio, cratio = float(np.median(times) / np.median(btimes)), float(np.median(cpu) / np.median(bcpu))
            results[M].update(baseline=args.baseline, baseline_median_ms=float(np.median(btimes)),
                              baseline_median_cpu_ms=float(np.median(bcpu)), ratio_to_baseline=ratio, cpu_ratio_to_baseline=cratio)
            line += (f"; {args.baseline} {np.median(btimes):.0f} ms wall, {np.median(bcpu):.0f} ms CPU: "
                     f"gnn / {args.baseline} = {ratio:.2f} wall, {cratio:.2f} CPU")
        print(line, flush=True)
    print(json.dumps({"threads": args.threads, "loadavg": os.getloadavg(), "paper_sizes": args.paper_sizes,
                      "tracker": {k: v for k, v in block.items() if k != "pick.lost_threshold"}, "results": results}))


if __name__ == "__main__":
    main()
