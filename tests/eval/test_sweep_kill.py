"""kill -9 a local sweep at random points; each resume completes it exactly (no run twice)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

from kill_resume import kill_and_resume

HERE = Path(__file__).parent
BASE = """
experiment: kill_test
mode: tracking
splits: [test, val]
dataset: {name: fake_synth, sequences: 2, frames: 6}
detector: {name: fake_oracle, num_grasps: 12, noise_m: 0.02}
tracker: {name: nearest}
eval: {bootstrap_samples: 50, record_sequences: 1, record_points: 300}
"""
SWEEP = """
sweep: killed
base: base.yaml
overrides: ["sweep.seeds=[0,1]", "detector.seed=${seed}"]
variants:
  nearest: []
  hold: [tracker.name=fake_hold]
"""


@pytest.mark.slow
def test_kill_9_then_resume_local(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "killed.yaml").write_text(SWEEP)
    env = dict(os.environ, TRACKING_ZOO_DATA=str(tmp_path / "data"))
    env.pop("TRACKING_ZOO_PLUGINS", None)
    cmd = [sys.executable, str(HERE / "sweep_driver.py"), "-q", "sweep", "killed.yaml"]
    report = kill_and_resume(cmd, tmp_path / "runs" / "killed", tmp_path, env, trials=10)
    print("\n".join(report))
    assert sum(": killed at" in r for r in report) >= 7  # most kills landed inside the sweep
