"""The executor tables: sweep and run folders read, runs of one tracker pooled."""

import json

import pytest

from tracking_zoo.errors import DataError
from tz_maniskill.tables import load, tables


def _summary(tracker, single, multi, reasons, wall):
    n = single[1] + multi[1]
    return {"tracker": {"name": tracker}, "episodes": n, "successes": single[0] + multi[0],
            "by_kind": {"single": {"episodes": single[1], "successes": single[0], "success_rate": single[0] / single[1]},
                        "multi": {"episodes": multi[1], "successes": multi[0], "success_rate": multi[0] / multi[1]}},
            "reasons": reasons, "wall_s_per_episode": wall}


def test_sweep_and_run_folders_pool_by_tracker(tmp_path):
    (tmp_path / "sweep" / "pose6d").mkdir(parents=True)
    (tmp_path / "sweep" / "pose6d" / "summary.json").write_text(json.dumps(
        _summary("pose6d", (1, 2), (0, 1), {"success": 1, "timeout": 2}, {"mean": 10.0, "max": 12.0})))
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "summary.json").write_text(json.dumps(
        _summary("pose6d", (2, 2), (1, 1), {"success": 3}, {"mean": 4.0, "max": 5.0})))
    s = load([tmp_path / "sweep", tmp_path / "run"])
    assert list(s) == ["pose6d"]
    p = s["pose6d"]
    assert (p["episodes"], p["successes"]) == (6, 4)
    assert p["by_kind"]["single"]["successes"] == 3 and p["by_kind"]["multi"]["episodes"] == 2
    assert p["reasons"] == {"success": 4, "timeout": 2}
    assert p["wall_s_per_episode"] == {"mean": pytest.approx(7.0), "max": 12.0}
    text = tables(s)
    assert "| pose6d | 3/4 (75 %) | 1/2 (50 %) | 4/6 |" in text and "| pose6d | 2 |" in text


def test_a_run_without_failures_gets_a_failure_column_of_zeros(tmp_path):
    (tmp_path / "summary.json").write_text(json.dumps(_summary("nearest", (2, 2), (1, 1), {"success": 3}, {"mean": 6.6, "max": 8.3})))
    text = tables(load([tmp_path]))
    assert "| variant | failures |" in text and "| nearest | 0 |" in text


def test_a_folder_without_summaries_is_a_data_error(tmp_path):
    with pytest.raises(DataError, match="not a run or sweep folder"):
        load([tmp_path])
