import json

import pytest
from omegaconf import OmegaConf

from tracking_zoo import atomic
from tracking_zoo.runs import RunDir


def test_create_gives_unique_stamped_folders(tmp_path):
    a = RunDir.create("exp", root=tmp_path)
    b = RunDir.create("exp", root=tmp_path)
    assert a.path != b.path and a.path.parent == b.path.parent == tmp_path / "exp"
    assert b.path.name.startswith(a.path.name)


def test_interrupted_summary_write_leaves_no_summary(tmp_path, monkeypatch):
    run = RunDir.create("exp", root=tmp_path)

    def crash(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(atomic.os, "fsync", crash)
    with pytest.raises(KeyboardInterrupt):
        run.write_summary({"splits": {}})
    assert not run.is_complete()
    assert list(run.path.iterdir()) == []  # no temp file left behind either


def test_files_written(tmp_path, fake_plugins):
    run = RunDir.create("exp", root=tmp_path)
    run.write_config(OmegaConf.create({"a": 1, "b": "${a}"}))
    run.write_plugins()
    run.write_csv("per_sequence.csv", [{"x": 1, "y": 2.5}, {"x": 3, "y": 4.0}])
    run.log("hello")
    assert OmegaConf.load(run.path / "config.yaml").b == 1
    plugins = json.loads((run.path / "plugins.json").read_text())
    assert {"name": "fake_hold", "distribution": "<registered: tests-fakes>", "version": "?"} in plugins["tracker"]
    assert "tracking_zoo_commit" in plugins
    assert (run.path / "per_sequence.csv").read_text() == "x,y\n1,2.5\n3,4.0\n"
    assert "hello" in (run.path / "log.txt").read_text()
    assert not run.is_complete()
    run.write_summary({"ok": True})
    assert run.is_complete()
