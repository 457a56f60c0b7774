"""The executor tables: sweep and run folders read, runs of one tracker pooled."""

import json

import pytest

from tracking_zoo.errors import DataError
from tz_maniskill.tables import load, main, tables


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


def _episodes(folder, rows):
    """An episodes.csv with the columns the multi-object failure table reads (and one it does not)."""
    lines = ["episode,kind,success,reason,object_switches,on_target_at_close"]
    lines += [",".join(str(x) for x in (i, *row)) for i, row in enumerate(rows)]
    (folder / "episodes.csv").write_text("\n".join(lines) + "\n")


def test_multi_object_failures_are_split_by_where_the_tracked_grasp_was_at_the_close(tmp_path):
    for name, rows in {"a": [("multi", True, "success", 1, True), ("multi", False, "wrong_object", 1, False),
                             ("multi", False, "grasp_failed", 0, True), ("single", False, "grasp_failed", 0, True)],
                       "b": [("multi", False, "timeout", 2, ""), ("multi", False, "target_lost", 0, "")]}.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "summary.json").write_text(json.dumps(
            _summary("gnn", (0, 1), (1, 3), {"success": 1}, {"mean": 1.0, "max": 1.0})))
        _episodes(tmp_path / name, rows)
    pooled = load([tmp_path / "a", tmp_path / "b"])["gnn"]
    # a: one failure on the target, one on another object (a switch); b: two that never closed, one switched
    assert pooled["multi_failures"] == {"on_target": 1, "off_target": 1, "no_close": 2, "switched": 2}
    assert "| gnn | 4 | 1 | 1 | 2 | 2 |" in tables({"gnn": pooled})


def test_a_run_without_episodes_csv_shows_no_multi_object_split(tmp_path):
    (tmp_path / "summary.json").write_text(json.dumps(_summary("nearest", (1, 1), (0, 1), {"success": 1}, {"mean": 1.0, "max": 1.0})))
    assert "| nearest | - | - | - | - | - |" in tables(load([tmp_path]))


def test_the_command_names_a_folder_without_summaries_in_one_line(tmp_path, capsys):
    assert main([str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and str(tmp_path) in err and "\n" not in err
