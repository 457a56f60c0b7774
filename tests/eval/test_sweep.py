"""Sweeps: variant folders, resume by fingerprint, seeds, failures, tables and the comparison recording."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass

import numpy as np
import pytest

import tracking_zoo as tz
from fakes import make_plugin_module
from tracking_zoo.cli import main
from tracking_zoo.errors import ConfigError
from tracking_zoo.eval.sweep import failures, run_sweep
from tracking_zoo.eval.table import TRACKING_COLUMNS, to_csv, to_markdown


class BoomTracker(tz.Tracker):
    """A tracker that raises on its second frame (a plugin bug, as a sweep meets it)."""

    name = "fake_boom"

    @dataclass
    class Config:
        message: str = "boom at update"

    def reset(self, frame, detections, targets):
        self.targets = targets

    def update(self, frame, detections):
        raise RuntimeError(self.cfg.message)


@pytest.fixture
def boom_plugin(register_plugin):
    return register_plugin(make_plugin_module("tests-boom", register_trackers=[BoomTracker]))


def events(folder):
    """[(event, run)] of a sweep's events.log."""
    return [tuple(line.split()[2:4]) for line in (folder / "events.log").read_text().splitlines()]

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


def test_resume_reruns_only_incomplete_runs(sweep_file):
    folder = run_sweep(sweep_file, [])
    done = (folder / "nearest" / "summary.json").stat().st_mtime_ns
    table = (folder / "table.csv").read_text()
    (folder / "hold" / "parts" / "val-seed0" / "summary.json").unlink()  # as if killed before its summary
    again = run_sweep(sweep_file, [], resume=folder)
    assert again == folder
    assert (folder / "nearest" / "summary.json").stat().st_mtime_ns == done
    assert (folder / "hold" / "summary.json").is_file()
    starts = [run for event, run in events(folder) if event == "start"]
    assert sorted(starts) == sorted(["nearest/test-seed0", "nearest/val-seed0", "hold/test-seed0", "hold/val-seed0",
                                     "hold/val-seed0"])
    timing = {"detector_ms_per_frame", "tracker_ms_per_frame"}
    strip = lambda text: [{k: v for k, v in r.items() if k not in timing} for r in csv.DictReader(text.splitlines())]  # noqa: E731
    assert strip((folder / "table.csv").read_text()) == strip(table)
    fp = json.loads((folder / "hold" / "parts" / "val-seed0" / "fingerprint.json").read_text())
    assert fp["id"] == json.loads((folder / "sweep.json").read_text())["runs"]["hold/val-seed0"]["id"]


def test_resume_refuses_a_changed_sweep(sweep_file):
    folder = run_sweep(sweep_file, [])
    with pytest.raises(ConfigError, match=r"variant 'nearest', key 'dataset.frames': 4 then, 3 now"):
        run_sweep(sweep_file, ["dataset.frames=3"], resume=folder)
    sweep_file.write_text(SWEEP.replace("[tracker.name=fake_hold]", "[tracker.name=fake_hold, tracker.max_jump_m=0.1]"))
    with pytest.raises(ConfigError, match=r"variant 'hold', key 'tracker.max_jump_m': 0.05 then, 0.1 now"):
        run_sweep(sweep_file, [], resume=folder)
    sweep_file.write_text(SWEEP + "  hold2: [tracker.name=fake_hold]\n")
    with pytest.raises(ConfigError, match=r"variant 'hold2' is new"):
        run_sweep(sweep_file, [], resume=folder)
    sweep_file.write_text(SWEEP)
    with pytest.raises(ConfigError, match=r"variant 'nearest', key 'sweep.seeds'"):
        run_sweep(sweep_file, ["sweep.seeds=[0,1]"], resume=folder)
    assert len(events(folder)) == 8  # the first sweep's 4 starts and 4 ends: nothing ran on a refused resume


def test_seeds_give_mean_and_std_beside_the_pooled_interval(sweep_file):
    seeds = [0, 1, 2]
    folder = run_sweep(sweep_file, ["sweep.seeds=[0,1,2]", "detector.seed=${seed}", "detector.noise_m=0.025",
                                     "dataset.sequences=3"])
    rows = [r for r in csv.DictReader(open(folder / "table.csv")) if r["variant"] == "nearest" and r["split"] == "test"]
    assert len(rows) == 1 and rows[0]["seeds"] == "3"
    assert list(rows[0])[: len(TRACKING_COLUMNS)] == TRACKING_COLUMNS
    parts = [json.loads((folder / "nearest" / "parts" / f"test-seed{k}" / "summary.json").read_text())["splits"]["test"]
             for k in seeds]
    per_seed = [p["mgta"] for p in parts]
    assert len(set(per_seed)) > 1  # the detector's seed follows the run's seed: the seeds differ
    assert float(rows[0]["mgta_seed_mean"]) == pytest.approx(np.mean(per_seed))
    assert float(rows[0]["mgta_seed_std"]) == pytest.approx(np.std(per_seed, ddof=1))
    pooled = json.loads((folder / "nearest" / "summary.json").read_text())["splits"]["test"]
    assert pooled["sequences"] == 9 and pooled["num_gt"] == sum(p["num_gt"] for p in parts)
    errors = sum(p["fn"] + p["fp"] + p["idsw"] for p in parts)
    assert pooled["mgta"] == pytest.approx(1 - errors / pooled["num_gt"])
    assert float(rows[0]["mgta"]) == pytest.approx(pooled["mgta"])
    assert float(rows[0]["mgta_ci95_lo"]) <= pooled["mgta"] <= float(rows[0]["mgta_ci95_hi"])
    seq_rows = list(csv.DictReader(open(folder / "nearest" / "per_sequence.csv")))
    assert sorted({r["seed"] for r in seq_rows}) == ["0", "1", "2"] and len(seq_rows) == 2 * 9
    assert "± " in (folder / "table.md").read_text()


def test_a_failing_variant_is_isolated(sweep_file, boom_plugin, capsys):
    sweep_file.write_text(SWEEP.replace("variants:\n", "variants:\n  boom: [tracker.name=fake_boom]\n"))
    rc = main(["sweep", str(sweep_file)])
    out, err = capsys.readouterr()
    folder = (sweep_file.parent / "runs" / "mini").iterdir().__next__()
    assert rc != 0 and out.strip().splitlines()[-1] == str(folder)
    assert "tz sweep: boom: failed: boom/test-seed0: RuntimeError: boom at update" in err
    assert failures(folder) == {"boom": "failed: boom/test-seed0: RuntimeError: boom at update"}
    assert "Traceback" in (folder / "boom" / "parts" / "test-seed0" / "error.txt").read_text()
    assert (folder / "nearest" / "summary.json").is_file() and (folder / "hold" / "summary.json").is_file()
    rows = list(csv.DictReader(open(folder / "table.csv")))
    assert [(r["variant"], r["status"]) for r in rows if r["variant"] == "boom"] == [
        ("boom", "failed: boom/test-seed0: RuntimeError: boom at update")] * 2
    assert all(r["status"] == "ok" and r["mgta"] for r in rows if r["variant"] != "boom")
    assert "| boom | failed: boom/test-seed0: RuntimeError: boom at update |" in (folder / "table.md").read_text()


def test_fail_fast_stops_at_the_first_failure(sweep_file, boom_plugin):
    sweep_file.write_text(SWEEP.replace("variants:\n", "variants:\n  boom: [tracker.name=fake_boom]\n"))
    folder = run_sweep(sweep_file, ["sweep.fail_fast=true"])
    assert [e for e in events(folder)] == [("start", "boom/test-seed0"), ("failed", "boom/test-seed0")]
    assert set(failures(folder)) == {"boom", "nearest", "hold"}
    assert failures(folder)["nearest"].startswith("not run")


@pytest.mark.parametrize("item, message", [
    ("sweep.backend=spark", "sweep.backend must be one of local, ray"),
    ("sweep.seedz=[0]", "Did you mean 'seeds'"),
    ("sweep.seeds=[0,0]", "distinct integers"),
    ("sweep.fail_fast=maybe", "true or false"),
    ("sweep.variants=[hodl]", "'hodl' is not a variant of .*mini.yaml. Did you mean 'hold'"),
])
def test_bad_sweep_keys(sweep_file, item, message):
    with pytest.raises(ConfigError, match=message):
        run_sweep(sweep_file, [item])


def test_variants_runs_only_the_named_ones(sweep_file):
    folder = run_sweep(sweep_file, ["sweep.variants=[hold]"])
    assert (folder / "hold" / "summary.json").is_file() and not (folder / "nearest").exists()
    rows = list(csv.DictReader(open(folder / "table.csv")))
    assert {r["variant"] for r in rows} == {"hold"}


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


def test_resume_of_a_folder_from_before_fingerprints(sweep_file):
    import shutil

    folder = run_sweep(sweep_file, [])
    doc = json.loads((folder / "sweep.json").read_text())
    del doc["runs"], doc["settings"]  # the old sweep.json: no fingerprints
    (folder / "sweep.json").write_text(json.dumps(doc))
    shutil.rmtree(folder / "nearest" / "parts")  # the old layout: a finished variant is its run folder
    shutil.rmtree(folder / "hold")  # and an unfinished one
    (folder / "events.log").unlink()
    kept = (folder / "nearest" / "summary.json").stat().st_mtime_ns
    run_sweep(sweep_file, [], resume=folder)
    run_sweep(sweep_file, [], resume=folder)  # a second resume keeps the old variant as well
    assert (folder / "nearest" / "summary.json").stat().st_mtime_ns == kept
    assert [run for event, run in events(folder) if event == "start"] == ["hold/test-seed0", "hold/val-seed0"]
    assert {r["variant"] for r in csv.DictReader(open(folder / "table.csv"))} == {"nearest", "hold"}


class SeededExecutor(tz.Executor):
    """Episodes whose successes depend on the run's seed (a stand-in for a simulator)."""

    name = "fake_seeded"

    @dataclass
    class Config:
        episodes: int = 4

    def run(self, detector, tracker, run_dir, seed):
        return [{"episode": i, "scene": f"single/cube{i}", "kind": "single", "object": f"cube{i}",
                 "success": i < seed + 1, "reason": "success" if i < seed + 1 else "timeout", "object_switches": 0,
                 "wall_s": 0.1, "recording": ""} for i in range(self.cfg.episodes)]


def test_an_executor_sweep_over_seeds(tmp_path, monkeypatch, register_plugin, fake_plugins, data_root):
    register_plugin(make_plugin_module("tests-seeded", register_executors=[SeededExecutor]))
    monkeypatch.chdir(tmp_path)
    (tmp_path / "exec.yaml").write_text("experiment: exec_test\nmode: executor\ndetector: {name: fake_detector}\n"
                                        "tracker: {name: fake_hold}\nexecutor: {name: fake_seeded}\n")
    (tmp_path / "ex.yaml").write_text("sweep: ex\nbase: exec.yaml\nvariants:\n  hold: []\n")
    folder = run_sweep(tmp_path / "ex.yaml", ["sweep.seeds=[0,1,2]"])
    summary = json.loads((folder / "hold" / "summary.json").read_text())
    rates = [json.loads((folder / "hold" / "parts" / f"seed{k}" / "summary.json").read_text())["success_rate"]
             for k in (0, 1, 2)]
    assert rates == [0.25, 0.5, 0.75]
    assert summary["seeds"]["success_rate"]["mean"] == pytest.approx(0.5)
    assert summary["seeds"]["success_rate"]["std"] == pytest.approx(0.25)
    assert (folder / "hold" / "episodes.csv").is_file()
    (row,) = list(csv.DictReader(open(folder / "table.csv")))
    assert row["variant"] == "hold" and float(row["success_rate"]) == 0.25  # the first seed's
    assert float(row["success_rate_seed_mean"]) == pytest.approx(0.5) and float(row["success_rate_seed_std"]) == 0.25


def test_table_puts_both_protocols_side_by_side_whichever_is_the_headline():
    strict = {"mgta": 0.5, "mgta_ci95": [0.4, 0.6], "trans_err_cm": 1.0, "rot_err_deg": 10.0, "protocol": "strict",
              "mgta_published": 0.2, "mgta_published_ci95": [0.1, 0.3], "trans_err_cm_published": 3.0,
              "rot_err_deg_published": 40.0}
    published = {"mgta": 0.2, "mgta_ci95": [0.1, 0.3], "trans_err_cm": 3.0, "rot_err_deg": 40.0,
                 "protocol": "published", "mgta_strict": 0.5, "mgta_strict_ci95": [0.4, 0.6],
                 "trans_err_cm_strict": 1.0, "rot_err_deg_strict": 10.0, "mgta_published": 0.2}
    row = "| 0.50 [0.40, 0.60] | 1.00 | 10.00 | 0.20 [0.10, 0.30] | 3.00 | 40.00 |"
    for m in (strict, published):
        md = to_markdown({"gnn": {"experiment": "e", "tracker": {"name": "gnn"}, "splits": {"seen": m}}})
        assert f"| gnn | seen {row}" in md
    without = dict(strict)
    for k in [k for k in without if "published" in k]:
        del without[k]
    assert "published MGTA" not in to_markdown({"gnn": {"experiment": "e", "splits": {"seen": without}}})
