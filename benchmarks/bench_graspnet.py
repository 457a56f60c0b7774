"""ms per frame of the graspnet detector at M = 512 / 1024 / 2048 on 20000-point clouds.

    python benchmarks/bench_graspnet.py [--checkpoint PATH] [--frames 5] [--threads 2] [--device cpu] [key=value ...]

The detector is graspnet's packaged defaults (plugins/tz_graspnet/defaults.yaml) with the
key=value overrides (e.g. ``crop_nsample=16``); M and the device come from the options.

Clouds come from the moving_synth quickstart split when it is generated (else a
synthetic table + objects cloud of 20000 points); each M runs one warm-up frame,
then ``--frames`` timed frames. Prints wall and CPU (process) ms per frame, the
load average (on a shared machine wall time grows with contention) and one JSON line.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np


def _clouds(n: int) -> list[np.ndarray]:
    """n clouds (20000, 3): the quickstart split's first frames, or :func:`synthetic_cloud` without them."""
    try:
        from tracking_zoo import registry

        ds = registry.get("dataset", "moving_synth")(registry.get("dataset", "moving_synth").Config())
        seq = ds.sequences("quickstart")[0]
        out = [f.points for _, f in zip(range(n), seq.frames())]
        if out and all(len(p) == 20000 for p in out):
            return out
    except Exception:  # noqa: BLE001 - fall back to a synthetic cloud
        pass
    return [synthetic_cloud()] * n


def synthetic_cloud() -> np.ndarray:
    """A table plane and five blobs (20000, 3) float32 in the camera frame, seeded."""
    rng = np.random.default_rng(0)
    table = np.c_[rng.uniform(-0.3, 0.3, (14000, 2)), 0.6 + rng.normal(0, 0.002, 14000)]
    objs = np.concatenate([rng.normal([x, y, 0.55], 0.025, (1200, 3)) for x, y in rng.uniform(-0.2, 0.2, (5, 2))])
    return np.concatenate([table, objs]).astype(np.float32)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint", default=None)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--ms", type=int, nargs="+", default=[512, 1024, 2048])
    ap.add_argument("overrides", nargs="*", help="detector keys, key=value")
    args = ap.parse_args()
    from omegaconf import OmegaConf

    from tracking_zoo.config import build, load_file

    block = load_file("detector:graspnet").detector
    block = OmegaConf.to_container(OmegaConf.merge(block, OmegaConf.from_dotlist(args.overrides)))
    block.pop("name", None)
    import torch

    import tracking_zoo as tz

    torch.set_num_threads(args.threads)
    clouds = _clouds(args.frames)
    results = {}
    for m in args.ms:
        kw = {**block, "num_grasps": m, "device": args.device}
        if args.checkpoint:
            kw["checkpoint"] = args.checkpoint
        det = build("detector", OmegaConf.create({"name": "graspnet", **kw}))
        frames = [tz.Frame(p, np.zeros_like(p), 0.0, np.eye(3), np.eye(4), index=i) for i, p in enumerate(clouds)]
        det.detect(frames[0])
        times, cpu = [], []
        for f in frames:
            t, c = time.perf_counter(), time.process_time()
            d = det.detect(f)
            times.append((time.perf_counter() - t) * 1000)
            cpu.append((time.process_time() - c) * 1000)
        assert 0 < len(d.grasps) <= m  # M, less the grasps below detector.min_score
        results[m] = {"ms_median": round(float(np.median(times)), 1), "ms_mean": round(float(np.mean(times)), 1),
                      "cpu_ms_median": round(float(np.median(cpu)), 1)}
        print(f"M={m:5d}  {results[m]['ms_median']:8.1f} ms/frame wall, {results[m]['cpu_ms_median']:8.1f} ms CPU "
              f"(median of {len(times)}, {len(clouds[0])} points, {args.threads} threads, {args.device})")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load average at the end: {load:.1f} on {os.cpu_count()} CPUs (wall times scale with contention)")
    print(json.dumps({"bench": "graspnet", "threads": args.threads, "points": len(clouds[0]), "load_avg": load, "ms_per_frame": results}))


if __name__ == "__main__":
    main()
