"""benchmarks/bench_gnn.py: gnn's update timed beside a baseline on the plugin's own scene generator."""

from __future__ import annotations

import json

import bench_gnn


def test_it_times_gnn_and_the_baseline_on_the_same_frames(run_script):
    out = run_script(bench_gnn, "--frames", 2, "--targets", 3, "--ms", 64, "--checkpoint", "", "--baseline", "nearest")
    lines = out.strip().splitlines()
    assert lines[0].startswith("M=64: median ") and "nearest" in lines[0] and "gnn / nearest = " in lines[0]
    report = json.loads(lines[-1])
    r = report["results"]["64"]
    assert r["frames"] == 2 and r["baseline"] == "nearest" and r["median_ms"] > 0
    assert r["ratio_to_baseline"] == r["median_ms"] / r["baseline_median_ms"]
