"""The tracking runner end to end on the fake dataset and detector."""

from __future__ import annotations

import csv
import json

import pytest

from tracking_zoo.config import compose
from tracking_zoo.experiment import execute
from tracking_zoo.runs import RunDir

SPLIT_KEYS = {
    "mgta", "mgta_ci95", "trans_err_cm", "rot_err_deg", "coverage", "detector_recall", "num_gt", "tp", "fp", "fn",
    "idsw", "object_switches", "switched_targets", "sequences", "frames", "detector_ms_per_frame", "tracker_ms_per_frame",
}
PUBLISHED_KEYS = {"mgta_published", "mgta_published_ci95", "trans_err_cm_published", "rot_err_deg_published",
                  "num_gt_published", "tp_published", "fp_published", "fn_published", "idsw_published"}

EXPERIMENT = """
experiment: eval_test
mode: tracking
splits: [test]
dataset: {name: fake_synth, sequences: 2, frames: 5}
detector: {name: fake_oracle, num_grasps: 16}
tracker: {name: nearest}
eval: {bootstrap_samples: 100, record_sequences: 1}
"""


@pytest.fixture
def experiment(tmp_path, synth_plugins, data_root):
    path = tmp_path / "exp.yaml"
    path.write_text(EXPERIMENT)
    return path


def test_run_writes_the_defined_files(experiment, tmp_path):
    cfg = compose(experiment, [])
    run = RunDir.create("eval_test", path=tmp_path / "run1")
    summary = execute(cfg, run)
    on_disk = json.loads((run.path / "summary.json").read_text())
    assert on_disk == summary
    assert set(summary) == {"experiment", "dataset", "detector", "tracker", "splits"}
    assert summary["detector"] == {"name": "fake_oracle", "num_grasps": 16}
    assert summary["tracker"] == {"name": "nearest"}
    s = summary["splits"]["test"]
    assert set(s) == SPLIT_KEYS | PUBLISHED_KEYS | {"protocol"}
    assert s["sequences"] == 2 and s["frames"] == 10 and s["num_gt"] == 2 * 4 * 4
    assert s["detector_recall"] == 1.0  # the oracle always detects every target
    assert s["mgta"] > 0.5 and s["mgta_ci95"][0] <= s["mgta"] <= s["mgta_ci95"][1]
    assert s["tp"] + s["fn"] == s["num_gt"]
    rows = list(csv.DictReader(open(run.path / "per_sequence.csv")))
    assert [r["sequence"] for r in rows] == ["test0", "test1"]
    assert rows[0]["detections_cached"] == "False"
    from tracking_zoo.eval.recording import entity_paths

    paths = entity_paths(run.recording_path)
    assert "/test/test0/cloud" in paths and "/test/test0/tracked" in paths and "/metrics/test/test0/tp" in paths
    assert not any(p.startswith("/test/test1") for p in paths)  # record_sequences: 1


def test_per_output_csv_only_when_asked(experiment, tmp_path):
    cfg = compose(experiment, [])
    run = RunDir.create("eval_test", path=tmp_path / "plain")
    execute(cfg, run)
    assert not (run.path / "per_output.csv").exists()
    run = RunDir.create("eval_test", path=tmp_path / "per_output")
    summary = execute(compose(experiment, ["eval.per_output=true"]), run)
    rows = list(csv.DictReader(open(run.path / "per_output.csv")))
    s = summary["splits"]["test"]
    present = [r for r in rows if r["present"] == "True"]
    assert len(present) == s["num_gt"]
    assert sum(r["matched_to"] != "-1" for r in present) == s["tp"]
    assert {r["sequence"] for r in rows} == {"test0", "test1"} and {r["split"] for r in rows} == {"test"}
    assert set(rows[0]) >= {"frame", "target", "score", "rot_err_deg", "within_gate", "on_object"}


def test_second_tracker_reuses_the_detection_cache(experiment, tmp_path, data_root):
    execute(compose(experiment, []), RunDir.create("eval_test", path=tmp_path / "a"))
    files = sorted((data_root / "detections").rglob("*.npz"))
    assert len(files) == 2
    mtimes = [f.stat().st_mtime_ns for f in files]
    summary = execute(compose(experiment, ["tracker.max_cost=1.0", "eval.record=false"]), RunDir.create("e", path=tmp_path / "b"))
    assert [f.stat().st_mtime_ns for f in files] == mtimes
    rows = list(csv.DictReader(open(tmp_path / "b" / "per_sequence.csv")))
    assert all(r["detections_cached"] == "True" for r in rows)
    assert summary["splits"]["test"]["detector_ms_per_frame"] > 0  # the cached, measured time
    assert not (tmp_path / "b" / "recording.rrd").exists()
    # a different detector config gets its own cache
    execute(compose(experiment, ["detector.noise_m=0.004", "eval.record=false"]), RunDir.create("e", path=tmp_path / "c"))
    assert len(sorted((data_root / "detections").rglob("*.npz"))) == 4


def test_unknown_split_is_a_clear_error(experiment, tmp_path):
    from tracking_zoo.errors import ConfigError

    with pytest.raises(ConfigError, match="no split 'nope'"):
        execute(compose(experiment, ["splits=[nope]"]), RunDir.create("e", path=tmp_path / "x"))
    assert not (tmp_path / "x" / "summary.json").exists()


def test_all_lost_tracker_summary_is_valid_json(experiment, tmp_path):
    summary = execute(compose(experiment, ["tracker.max_cost=-1.0", "eval.record=false"]), RunDir.create("e", path=tmp_path / "l"))
    s = summary["splits"]["test"]
    assert s["mgta"] == 0.0 and s["coverage"] == 0.0 and s["tp"] == 0
    assert s["trans_err_cm"] is None and s["rot_err_deg"] is None  # no output ever: no error to average
    json.loads((tmp_path / "l" / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(f"{c} in JSON"))


def test_cache_key_follows_config_split_and_data():
    from tracking_zoo.eval.detection_cache import cache_key

    det = {"name": "d", "num_grasps": 8}
    data = {"name": "ds", "splits": {"a": {"n": 1}, "b": {"n": 2}}}
    key = cache_key(det, data, "a", "a-123")
    assert key == cache_key(det, {"name": "ds", "splits": {"a": {"n": 1}, "b": {"n": 5}}}, "a", "a-123")  # other split
    assert key != cache_key(det, {"name": "ds", "splits": {"a": {"n": 3}, "b": {"n": 2}}}, "a", "a-123")
    assert key != cache_key({"name": "d", "num_grasps": 16}, data, "a", "a-123")
    assert key != cache_key(det, data, "a", "a-456")  # regenerated data


def test_cache_key_follows_the_files_the_detector_names(tmp_path, synth_plugins):
    from tracking_zoo.eval.detection_cache import DetectionCache, detector_identity

    ckpt = tmp_path / "weights.pt"
    ckpt.write_bytes(b"first training")
    det = {"name": "fake_oracle", "num_grasps": 8, "checkpoint": str(ckpt), "note": "not a path"}
    data = {"name": "ds"}
    ident = detector_identity(det)
    assert set(ident["files"]) == {str(ckpt)} and ident["version"] is not None  # registered by the fixture
    key = DetectionCache(det, data, "a", root=tmp_path).key
    assert DetectionCache(det, data, "a", root=tmp_path).key == key
    ckpt.write_bytes(b"retrained, same path")
    assert DetectionCache(det, data, "a", root=tmp_path).key != key
    missing = dict(det, checkpoint=str(tmp_path / "absent.pt"))
    assert detector_identity(missing)["files"] == {}
