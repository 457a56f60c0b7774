"""tz compare over two sweeps and one run: the table with differing keys, compare.rrd
(one entity root per run, camera views, a plot per metric) and report.html with its figures."""

from __future__ import annotations

import csv
import re

import pytest

from tracking_zoo.cli import main
from tracking_zoo.eval.recording import PLOTS, blueprint_views, entity_paths
from tracking_zoo.eval.sweep import run_sweep

from test_sweep import BASE, SWEEP  # the same two-variant sweep (nearest, hold) on splits test and val


@pytest.fixture
def three(tmp_path, monkeypatch, synth_plugins, fake_plugins, data_root, capsys):
    """Two sweeps (frames 4 and 3) and one run (noisier detector), as folders."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "mini.yaml").write_text(SWEEP)
    a = run_sweep(tmp_path / "mini.yaml", [])
    b = run_sweep(tmp_path / "mini.yaml", ["dataset.frames=3"])
    assert main(["run", "base.yaml", "detector.noise_m=0.02"]) == 0
    run = capsys.readouterr().out.strip().splitlines()[-1]
    return a, b, tmp_path / run


def test_compare_writes_table_recording_and_report(three, capsys, tmp_path):
    a, b, run = three
    assert main(["compare", str(a), str(b), str(run)]) == 0
    out = tmp_path / capsys.readouterr().out.strip().splitlines()[-1]
    assert out.parent.name == "compare" and out.is_dir()

    rows = list(csv.DictReader(open(out / "table.csv")))
    assert [r["split"] for r in rows] == ["test", "val"] * 5
    rows = rows[::2]  # the test split's rows
    names = [r["run"] for r in rows]
    assert len(set(names)) == 5
    assert names[:2] == [f"{a.name}.nearest", f"{a.name}.hold"] and names[-1] == run.name
    # the keys that differ are columns; the keys all runs share are not
    assert {"dataset.frames", "tracker.name", "detector.noise_m"} <= set(rows[0]) and "dataset.sequences" not in rows[0]
    assert [r["dataset.frames"] for r in rows] == ["4", "4", "3", "3", "4"]
    assert [r["tracker.name"] for r in rows] == ["nearest", "fake_hold", "nearest", "fake_hold", "nearest"]
    assert all(r["mgta"] != "" for r in rows)

    roots = {p.split("/")[1] for p in entity_paths(out / "compare.rrd") if not p.startswith("/__")}
    assert roots == set(names)  # one entity root per run, nothing else
    paths = set(entity_paths(out / "compare.rrd"))
    for name in names:
        assert f"/{name}/test/test0/camera" in paths and f"/{name}/test/test0/tracked" in paths
    views = blueprint_views(out / "compare.rrd")
    spatial = [v for v in views if v["kind"] == "3D"]
    assert sorted(v["origin"] for v in spatial) == sorted(f"/{n}/test/test0" for n in names)
    assert all(v["eye"] == {"position": [0.0, 0.0, 0.0], "look_target": [0.0, 0.0, 1.0], "eye_up": [0.0, -1.0, 0.0]}
               for v in spatial)  # each opens at its camera, looking down the camera's z axis
    plots = {v["name"]: v["contents"] for v in views if v["kind"] == "TimeSeries"}
    assert set(plots) == set(PLOTS)
    for title, scalars in PLOTS.items():  # one plot per metric, every run's series overlaid
        assert {p.split("/")[1] for p in plots[title]} == set(names)
        assert {p.rsplit("/", 1)[-1] for p in plots[title]} == set(scalars)
    assert any(v["kind"] == "TextDocument" for v in views)  # the colour legend

    page = (out / "report.html").read_text()
    images = re.findall(r'<img src="([^"]+)"', page)
    assert images and all((out / src).is_file() and (out / src).read_bytes()[:4] == b"\x89PNG" for src in images)
    assert sorted(p.relative_to(out).as_posix() for p in (out / "figures").glob("*.png")) == sorted(images)
    assert "http" not in page.split("<body>")[1]  # nothing fetched from a server
    for name in names:
        assert f"<td>{name}</td>" in page


def test_a_single_run_recording_has_the_same_layout(three):
    _, _, run = three
    views = blueprint_views(run / "recording.rrd")
    spatial = [v for v in views if v["kind"] == "3D"]
    assert [v["origin"] for v in spatial] == ["/test/test0"] and spatial[0]["eye"]["look_target"] == [0.0, 0.0, 1.0]
    assert {v["name"] for v in views if v["kind"] == "TimeSeries"} == set(PLOTS)
    assert "/legend" in entity_paths(run / "recording.rrd")


def test_compare_refuses_a_folder_that_is_neither(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["compare", str(tmp_path / "empty")]) == 2
    assert "neither a run folder" in capsys.readouterr().err


def test_differing_keys_compare_plugin_options_within_a_plugin():
    from tracking_zoo.eval.comparison import differing_keys

    configs = {
        "a": {"seed": 0, "tracker.name": "pose6d", "tracker.keyframes": 8, "detector.num_grasps": 1024},
        "b": {"seed": 0, "tracker.name": "pose6d", "tracker.keyframes": 4, "detector.num_grasps": 1024},
        "c": {"seed": 0, "tracker.name": "nearest", "tracker.max_cost": 1.0, "detector.num_grasps": 512},
        "d": {"seed": 0, "tracker.name": "nearest", "tracker.max_cost": 1.0, "detector.num_grasps": 512, "eval.new": 1},
    }
    assert differing_keys(configs) == ["detector.num_grasps", "tracker.keyframes", "tracker.name"]
