"""Sweeps: variant folders, resume, tables and the comparison recording."""

from __future__ import annotations

import csv
import json

import pytest

from tracking_zoo.eval.sweep import run_sweep
from tracking_zoo.eval.table import TRACKING_COLUMNS, to_csv, to_markdown

BASE = """
experiment: sweep_test
mode: tracking
splits: [test, val]
dataset: {name: fake_synth, sequences: 2, frames: 4}
detector: {name: fake_oracle, num_grasps: 12}
tracker: {name: nearest}
eval: {bootstrap_samples: 50, record_sequences: 1, record_points: 300}
"""
SWEEP = """
sweep: mini
base: base.yaml
variants:
  nearest: []
  hold: [tracker.name=fake_hold]
"""


@pytest.fixture
def sweep_file(tmp_path, monkeypatch, synth_plugins, fake_plugins, data_root):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "mini.yaml").write_text(SWEEP)
    return tmp_path / "mini.yaml"


def test_sweep_runs_variants_and_writes_tables(sweep_file, tmp_path, data_root):
    folder = run_sweep(sweep_file, ["dataset.frames=3"])
    assert folder.parent == tmp_path / "runs" / "mini"
    for v in ("nearest", "hold"):
        assert (folder / v / "summary.json").is_file() and (folder / v / "config.yaml").is_file()
    # the two variants differ only in the tracker: one cache of detections per split
    assert len(list((data_root / "detections").rglob("*.npz"))) == 4
    rows = list(csv.DictReader(open(folder / "table.csv")))
    assert list(rows[0].keys()) == TRACKING_COLUMNS
    assert [(r["variant"], r["split"]) for r in rows] == [("nearest", "test"), ("nearest", "val"), ("hold", "test"), ("hold", "val")]
    near = json.loads((folder / "nearest" / "summary.json").read_text())["splits"]["test"]
    assert float(rows[0]["mgta"]) == pytest.approx(near["mgta"])
    assert near["frames"] == 2 * 3  # the command-line override reached every variant
    md = (folder / "table.md").read_text()
    assert "| nearest |" in md and "| hold |" in md and "test MGTA" in md and "val MGTA" in md
    from tracking_zoo.eval.recording import entity_paths

    paths = entity_paths(folder / "compare.rrd")
    assert "/nearest/test/test0/cloud" in paths and "/hold/test/test0/tracked" in paths
    from rerun.chunk import RrdReader

    assert RrdReader(str(folder / "compare.rrd")).blueprints()  # the side-by-side layout ships with it


def test_resume_skips_complete_variants(sweep_file):
    folder = run_sweep(sweep_file, [])
    done = (folder / "nearest" / "summary.json").stat().st_mtime_ns
    (folder / "hold" / "summary.json").unlink()  # as if interrupted
    again = run_sweep(sweep_file, [], resume=folder)
    assert again == folder
    assert (folder / "nearest" / "summary.json").stat().st_mtime_ns == done
    assert (folder / "hold" / "summary.json").is_file()


def test_bad_variant_fails_before_running(sweep_file, tmp_path):
    from tracking_zoo.errors import ConfigError

    sweep_file.write_text(SWEEP + "  broken: [tracker.max_cots=1]\n")
    with pytest.raises(ConfigError, match="broken"):
        run_sweep(sweep_file, [])
    assert not (tmp_path / "runs").exists()


def test_tables_for_executor_summaries():
    summaries = {
        "gnn": {"experiment": "ex", "executor": {"name": "maniskill"}, "detector": {"name": "antipodal"},
                "tracker": {"name": "gnn"}, "episodes": 10, "successes": 7, "success_rate": 0.7, "object_switches": 1},
    }
    text = to_csv(summaries)
    rows = list(csv.DictReader(text.splitlines()))
    assert rows == [{"variant": "gnn", "tracker": "gnn", "detector": "antipodal", "episodes": "10", "successes": "7",
                     "success_rate": "0.7", "object_switches": "1"}]
    assert "| gnn | gnn | antipodal | 10 | 7 | 0.70 | 1 |" in to_markdown(summaries)
    summaries["gnn"]["by_kind"] = {"single": {"episodes": 4, "successes": 4, "success_rate": 1.0},
                                   "multi": {"episodes": 6, "successes": 3, "success_rate": 0.5}}
    assert to_csv(summaries).splitlines()[0].endswith("object_switches,single_success_rate,multi_success_rate")
    assert "| gnn | gnn | antipodal | 10 | 7 | 0.70 | 1 | 1.00 | 0.50 |" in to_markdown(summaries)
