"""Annotate object sets (filling the cache) and report time and label statistics per object.

    python benchmarks/bench_annotation.py [seen similar novel ...] [--points 300 --views 300]

Prints one line per object (wall s, CPU s, candidates, share scored, share with mu <= 0.4,
collision-free force-closure grasps) and totals; objects already cached are timed as read.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sets", nargs="*", default=["seen", "similar", "novel"])
    ap.add_argument("--points", type=int, default=300)
    ap.add_argument("--views", type=int, default=300)
    args = ap.parse_args()

    from tracking_zoo.objects.annotation import AnnotationSettings, annotate, cache_path
    from tracking_zoo.objects.library import load_object_set

    settings = AnnotationSettings(num_points=args.points, num_views=args.views)
    total_wall = total_cpu = 0.0
    rows = []
    for spec in args.sets:
        for obj in load_object_set(spec):
            cached = cache_path(obj, settings).exists()
            t0, c0 = time.perf_counter(), time.process_time()
            ann = annotate(obj, settings)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            total_wall += wall
            total_cpu += cpu
            s = ann.scores
            good = int(((s > 0) & ~ann.collision).sum())
            rows.append((s.size, (s > 0).mean(), ((s > 0) & (s <= 0.4 + 1e-6)).mean(), good))
            print(f"{spec:8s} {obj.name:16s} {'cached' if cached else 'computed':8s} wall {wall:6.1f} s  cpu {cpu:6.1f} s  "
                  f"candidates {s.size}  scored {rows[-1][1]:.3f}  mu<=0.4 {rows[-1][2]:.4f}  grasps {good}", flush=True)
    arr = np.array(rows, dtype=np.float64)
    print(f"{len(rows)} objects: wall {total_wall:.0f} s ({total_wall / len(rows):.1f} s/object), "
          f"cpu {total_cpu:.0f} s ({total_cpu / len(rows):.1f} s/object), load average {os.getloadavg()[0]:.1f}; "
          f"candidates/object {arr[:, 0].mean():.0f}; scored {arr[:, 1].mean():.3f}; mu<=0.4 {arr[:, 2].mean():.4f}; "
          f"collision-free force-closure grasps/object {arr[:, 3].mean():.0f}")


if __name__ == "__main__":
    main()
