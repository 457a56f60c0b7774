"""benchmarks/bench_antipodal.py: one timed frame of a small rendered scene."""

from __future__ import annotations

import re

import bench_antipodal


def test_it_times_the_detector_and_counts_what_it_returns(run_script):
    out = run_script(bench_antipodal, "--frames", 1, "--points", 3000, "--grasps", 16)
    m = re.search(r"antipodal: (\d+) points, M=16: median [\d.]+ ms/frame, mean [\d.]+ ms/frame over 1 frames .*"
                  r"grasps returned: min (\d+), median (\d+)", out)
    assert m, out
    assert int(m[1]) == 3000 and 0 < int(m[2]) <= 16
