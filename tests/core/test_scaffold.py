"""``tz plugin new``: scaffolds that install, are listed, pass the contract suite and run in a sweep."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tracking_zoo.cli import main
from tracking_zoo.errors import InputError
from tracking_zoo.paths import project_root
from tracking_zoo.scaffold import KINDS, class_name, render


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_renders_python_that_compiles(kind):
    files = render(kind, "my_thing")
    assert set(files) == {"pyproject.toml", "README.md", "tz_my_thing/__init__.py", "tz_my_thing/defaults.yaml",
                          "tests/test_my_thing.py"}
    for rel, text in files.items():
        if rel.endswith(".py"):
            compile(text, rel, "exec")
    assert f"class {class_name(kind, 'my_thing')}(tz.{kind.capitalize()})" in files["tz_my_thing/__init__.py"]
    assert 'my_thing = "tz_my_thing"' in files["pyproject.toml"]


def test_bad_kind_name_and_occupied_folder(tmp_path, capsys):
    with pytest.raises(InputError, match="kind"):
        render("planner", "x")
    with pytest.raises(InputError, match="lower case"):
        render("tracker", "My-Tracker")
    (tmp_path / "taken").mkdir()
    (tmp_path / "taken" / "file").write_text("x")
    assert main(["plugin", "new", "tracker", "ok", "--dir", str(tmp_path / "taken")]) == 2
    assert "already exists" in capsys.readouterr().err


def test_the_template_folder_is_the_tracker_scaffold():
    folder = project_root() / "plugins" / "_template"
    for rel, text in render("tracker", "example").items():
        assert (folder / rel).read_text() == text, f"plugins/_template/{rel}: rerun tz plugin new tracker example --dir plugins/_template"


def _env(site: Path, data: Path, only: str | None = None) -> dict:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")]),
               TRACKING_ZOO_DATA=str(data))
    env.pop("TRACKING_ZOO_PLUGINS", None)
    if only is not None:
        env["TRACKING_ZOO_PLUGINS"] = only
    return env


@pytest.mark.slow
def test_scaffolds_install_are_listed_pass_the_suite_and_run_in_a_sweep(tmp_path, capsys):
    site, data = tmp_path / "site", tmp_path / "data"
    names = {"tracker": "toy_follow", "detector": "toy_top", "dataset": "toy_box"}
    for kind, name in names.items():
        assert main(["plugin", "new", kind, name, "--dir", str(tmp_path / name)]) == 0
        folder = Path(capsys.readouterr().out.strip().splitlines()[-1])
        # a real install (wheel build from pyproject.toml), into a folder of its own, not the venv
        subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                        "--target", str(site), str(folder)], check=True, capture_output=True)
        assert (site / f"tz_{name}" / "defaults.yaml").is_file()

    tz = [sys.executable, "-m", "tracking_zoo.cli"]
    listed = subprocess.run([*tz, "plugins", "--json"], capture_output=True, text=True, env=_env(site, data))
    doc = json.loads(listed.stdout)
    for kind, name in names.items():
        assert {"name": name, "distribution": f"tz-{name.replace('_', '-')}", "version": "0.1.0"} in doc[kind], doc[kind]

    own = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-o", "addopts=",
                          str(tmp_path / "toy_follow" / "tests")], capture_output=True, text=True,
                         env=_env(site, data), cwd=tmp_path)
    assert own.returncode == 0, own.stdout[-3000:]

    (tmp_path / "exp.yaml").write_text(
        "experiment: scaffolded\nsplits: [toy]\ndataset: {name: toy_box, sequences: 2, frames: 4}\n"
        "detector: {name: toy_top, num_grasps: 16}\ntracker: {name: toy_follow}\neval: {record: false, bootstrap_samples: 50}\n")
    (tmp_path / "sweep.yaml").write_text(
        "sweep: scaffolded\nbase: exp.yaml\nvariants:\n  toy_follow: []\n  nearest: [tracker.name=nearest]\n")
    swept = subprocess.run([*tz, "--quiet", "sweep", str(tmp_path / "sweep.yaml")], capture_output=True, text=True,
                           env=_env(site, data), cwd=tmp_path)
    assert swept.returncode == 0, swept.stderr[-3000:]
    folder = Path(swept.stdout.strip().splitlines()[-1])
    rows = list(csv.DictReader(open(folder / "table.csv")))
    assert {(r["variant"], r["split"]) for r in rows} == {("toy_follow", "toy"), ("nearest", "toy")}
    summary = json.loads((folder / "toy_follow" / "summary.json").read_text())
    assert summary["tracker"] == {"name": "toy_follow", "max_jump_m": 0.02}  # its declared summary_keys
    assert summary["splits"]["toy"]["sequences"] == 2 and summary["splits"]["toy"]["num_gt"] == 2 * 3 * 3
