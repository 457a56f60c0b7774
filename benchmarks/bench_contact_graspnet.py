"""ms per frame of contact_graspnet beside antipodal and graspnet, at 20000 points, M = 1024, on 1 and 2 threads.

    python benchmarks/bench_contact_graspnet.py [--frames 5] [--threads 1 2] [--num-grasps 1024]
        [--backends torch onnx] [--markdown]

Each detector runs its packaged defaults (``detector:NAME``) on the CPU with M = --num-grasps; a
detector with a ``backend`` option runs once per ``--backends`` value (rows ``NAME[BACKEND]``; the
default: its packaged backend only). Clouds are frames of the moving_synth quickstart split
(generated on first use). For each thread count (torch's, and each detector's ``threads`` option;
open3d and BLAS as each detector sets them) every detector runs one warm-up frame, then the
detectors take turns frame by frame, so that a shared machine's load falls on all of them alike.
Prints wall and CPU (process) ms per frame (median), each detector's wall time as a ratio to the
first row's (antipodal's) in the same run, the load average, and one JSON line; with ``--markdown`` also
one Markdown table of the same figures (a row per thread count and detector).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

DETECTORS = ("antipodal", "graspnet", "contact_graspnet")


def _frames(n: int) -> list:
    from tracking_zoo.config import build, compose

    cfg = compose("configs/experiment/quickstart.yaml")
    seq = build("dataset", cfg.dataset).sequences("quickstart")[0]
    return [f for _, f in zip(range(n), seq.frames())]


def _detectors(names: list[str], m: int, backends: list[str], threads: int) -> dict:
    """``{row name: built detector}``: each of ``names`` at M = m on the CPU with its ``threads`` option (where
    it has one) set to ``threads``, once per backend where it has the option."""
    from omegaconf import OmegaConf

    from tracking_zoo.config import build, load_file

    out = {}
    for name in names:
        block = load_file(f"detector:{name}").detector
        over = {"num_grasps": m, **({"device": "cpu"} if "device" in block else {}),
                **({"threads": threads} if "threads" in block else {})}
        if "backend" in block and backends:
            for b in backends:
                out[f"{name}[{b}]"] = build("detector", OmegaConf.merge(block, {**over, "backend": b}))
        else:
            out[name] = build("detector", OmegaConf.merge(block, over))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--num-grasps", type=int, default=1024)
    ap.add_argument("--detectors", nargs="+", default=list(DETECTORS))
    ap.add_argument("--backends", nargs="+", default=[], help="backends of the detectors that have the option")
    ap.add_argument("--markdown", action="store_true", help="also print the figures as one Markdown table")
    args = ap.parse_args()
    import torch

    frames = _frames(args.frames)
    results: dict[str, dict] = {}
    for threads in args.threads:
        torch.set_num_threads(threads)
        dets = _detectors(args.detectors, args.num_grasps, args.backends, threads)
        for det in dets.values():
            det.detect(frames[0])
        wall: dict[str, list[float]] = {n: [] for n in dets}
        cpu: dict[str, list[float]] = {n: [] for n in dets}
        for f in frames:
            for name, det in dets.items():
                t, c = time.perf_counter(), time.process_time()
                det.detect(f)
                wall[name].append((time.perf_counter() - t) * 1000)
                cpu[name].append((time.process_time() - c) * 1000)
        first = next(iter(dets))
        base = np.median(wall[first])
        results[str(threads)] = {
            name: {"ms_median": round(float(np.median(wall[name])), 1), "cpu_ms_median": round(float(np.median(cpu[name])), 1),
                   f"ratio_to_{first}": round(float(np.median(wall[name]) / base), 2)}
            for name in dets
        }
        print(f"threads {threads} (load average {os.getloadavg()[0]:.1f}):")
        for name, r in results[str(threads)].items():
            print(f"  {name:17s} {r['ms_median']:8.1f} ms wall  {r['cpu_ms_median']:8.1f} ms CPU  "
                  f"x{r[f'ratio_to_{first}']:.2f} of {first}")
    print(json.dumps({"points": int(len(frames[0].points)), "num_grasps": args.num_grasps, "frames": len(frames),
                      "load_average": round(os.getloadavg()[0], 2), "threads": results}))
    if args.markdown:
        print(markdown(results, first))


def markdown(results: dict[str, dict], base: str) -> str:
    """``results`` ({threads: {detector: figures}}) as a Markdown table, a row per thread count and detector."""
    lines = [f"| threads | detector | wall ms | CPU ms | wall / {base} |", "|---|---|---|---|---|"]
    for threads, by_detector in results.items():
        for name, r in by_detector.items():
            lines.append(f"| {threads} | {name} | {r['ms_median']:.0f} | {r['cpu_ms_median']:.0f} | "
                         f"{r[f'ratio_to_{base}']:.2f} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
