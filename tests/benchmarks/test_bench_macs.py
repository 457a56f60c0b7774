"""benchmarks/bench_macs.py: multiply-adds per frame and the CPU's matrix-product rate."""

from __future__ import annotations

import json

import bench_macs
import pytest


def test_a_known_product_counts_its_multiply_adds():
    import torch

    a, b = torch.randn(32, 16), torch.randn(16, 8)
    assert bench_macs.count_macs(lambda: a @ b) == pytest.approx(32 * 16 * 8 / 1e9)


def test_it_counts_gnn_and_a_detector_and_prices_them_at_the_measured_rate(run_script):
    out = run_script(bench_macs, "--ms", 64, "--targets", 3, "--threads", 1, "--detectors", "graspnet",
                     "--checkpoint", "")
    lines = out.strip().splitlines()
    assert lines[0].startswith("1 thread(s): ") and "G multiply-adds/s" in lines[0]
    report = json.loads(lines[-1])
    macs = report["gmacs_per_frame"]
    assert set(macs) == {"gnn hybrid", "gnn pick", "graspnet"} and all(g > 0 for g in macs.values())
    rate = report["gemm_gmacs_per_s"]["1"]
    assert rate > 0
    for name, g in macs.items():
        assert report["floor_ms"][name]["1"] == pytest.approx(1000 * g / rate)
        assert f"{name}: {g:.2f} G multiply-adds per frame (M=64)" in out
