"""benchmarks/bench_contact_graspnet.py: the detectors take turns on the same frames, at M = 16."""

from __future__ import annotations

import json

import bench_contact_graspnet
from tracking_zoo.testing.scene import box_frame


def test_each_detector_gets_a_time_and_a_ratio_to_the_first(run_script, monkeypatch):
    monkeypatch.setattr(bench_contact_graspnet, "_frames", lambda n: [box_frame(index=i) for i in range(n)])
    out = run_script(bench_contact_graspnet, "--frames", 1, "--threads", 1, "--num-grasps", 16,
                     "--detectors", "antipodal", "contact_graspnet", "--markdown")
    lines = out.strip().splitlines()
    report = json.loads(next(line for line in lines if line.startswith("{")))
    assert report["num_grasps"] == 16 and report["frames"] == 1
    by_detector = report["threads"]["1"]
    assert set(by_detector) == {"antipodal", "contact_graspnet"}
    assert by_detector["antipodal"]["ratio_to_antipodal"] == 1.0
    assert all(r["ms_median"] > 0 for r in by_detector.values())
    rows = [line for line in lines if line.startswith("| 1 |")]
    assert [r.split("|")[2].strip() for r in rows] == ["antipodal", "contact_graspnet"]
