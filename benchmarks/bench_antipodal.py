"""Time the ``antipodal`` detector on rendered table scenes (20000 points, M = 1024 by default).

    python benchmarks/bench_antipodal.py [--frames 10] [--points 20000] [--grasps 1024]

Prints wall ms/frame (median and mean over the frames after one warm-up), CPU ms/frame, the
machine's load average (the machine is shared: wall time depends on it) and grasps returned.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np


def scenes(n: int, num_points: int, seed: int = 0):
    """Yield (points, objects, world poses, camera pose) of n random scenes of 3-5 seen objects."""
    from scipy.spatial.transform import Rotation

    from tracking_zoo.geometry import make_pose
    from tracking_zoo.objects.library import load_object_set
    from tracking_zoo.objects.render import intrinsics, look_at, render_cloud

    objs = load_object_set("seen")
    rng = np.random.default_rng(seed)
    K = intrinsics(640, 360, 70.0)
    for _ in range(n):
        chosen = [objs[i] for i in rng.choice(len(objs), rng.integers(3, 6), replace=False)]
        poses = []
        for k, o in enumerate(chosen):
            angle = 2 * np.pi * k / len(chosen)
            xy = 0.12 * np.array([np.cos(angle), np.sin(angle)])
            poses.append(make_pose(Rotation.from_euler("z", rng.uniform(0, 2 * np.pi)).as_matrix(), [*xy, 0.0]))
        eye = np.array([0.0, -0.45, 0.45]) + rng.uniform(-0.05, 0.05, 3)
        cam = look_at(eye, np.array([0.0, 0.0, 0.03]))
        pts, _, _ = render_cloud(chosen, poses, cam, K, num_points=num_points, rng=rng)
        yield pts, chosen, poses, cam


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--points", type=int, default=20000)
    ap.add_argument("--grasps", type=int, default=1024)
    args = ap.parse_args()

    from tz_antipodal import AntipodalDetector

    det = AntipodalDetector(AntipodalDetector.Config(num_grasps=args.grasps))
    clouds = [s[0] for s in scenes(args.frames + 1, args.points)]
    det.detect_points(clouds[0])  # warm-up (imports, open3d start)
    times, cpu, counts = [], [], []
    for pts in clouds[1:]:
        t0, c0 = time.perf_counter(), time.process_time()
        g = det.detect_points(pts)
        times.append(1000 * (time.perf_counter() - t0))
        cpu.append(1000 * (time.process_time() - c0))
        counts.append(len(g))
    print(f"antipodal: {len(clouds[0])} points, M={args.grasps}: median {np.median(times):.1f} ms/frame, "
          f"mean {np.mean(times):.1f} ms/frame over {len(times)} frames (CPU time {np.median(cpu):.1f} ms/frame, "
          f"load average {os.getloadavg()[0]:.1f}); grasps returned: "
          f"min {min(counts)}, median {int(np.median(counts))}")


if __name__ == "__main__":
    main()
