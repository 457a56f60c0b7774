"""benchmarks/bench_detector_recall.py: recall of the fake oracle detector (the targets jittered by 3 mm)."""

from __future__ import annotations

import bench_detector_recall as bench
from tracking_zoo.config import compose


def test_a_detector_that_holds_every_target_has_recall_one(synth_experiment):
    cfg = compose(synth_experiment)
    r = bench.recall(cfg, "test", 1, wanted=[1, 3], prefixes=[1])
    hits, present = bench.total(r)
    assert present > 0 and hits == present
    assert len(r["cpu_ms"]) == 2 and r["prefix_hits"][1][1] == present and r["prefix_hits"][1][0] <= present
    table = bench.markdown({("fake_oracle", 16): {"test": r}}, ["test"])
    assert table.splitlines()[0] == f"| detector | M | test ({present} target-frames) |"
    assert table.splitlines()[2] == "| fake_oracle | 16 | 1.000 |"
