"""benchmarks/bench_graspnet.py: the shipped checkpoint timed at two small M on the synthetic cloud."""

from __future__ import annotations

import json

import bench_graspnet


def test_every_m_gets_its_grasps_and_a_time(run_script, monkeypatch):
    monkeypatch.setattr(bench_graspnet, "_clouds", lambda n: [bench_graspnet.synthetic_cloud()] * n)
    out = run_script(bench_graspnet, "min_score=0", "--frames", 1, "--threads", 1, "--ms", 16, 32)  # blobs score low
    report = json.loads(out.strip().splitlines()[-1])
    assert report["bench"] == "graspnet" and report["points"] == 20000
    assert set(report["ms_per_frame"]) == {"16", "32"}
    assert all(r["ms_median"] > 0 and r["cpu_ms_median"] > 0 for r in report["ms_per_frame"].values())
