"""The benchmark scripts import each other by module name (``benchmarks/`` on the path); ``run_script``
runs one's ``main`` as its command line would, and ``synth_experiment`` is an experiment on the eval
tests' fake dataset and oracle detector (tests/eval/synthetic.py), for scripts that take ``--config``."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from plugins.gnn.conftest import tiny  # noqa: F401  (the fixture, shared)
from tracking_zoo.paths import project_root

sys.path.insert(0, str(project_root() / "benchmarks"))
sys.path.insert(0, str(Path(__file__).parents[1] / "eval"))  # tests/eval/synthetic.py


@pytest.fixture
def run_script(monkeypatch, capsys):
    """``run(module, *argv)``: the script module's ``main()`` with ``argv`` in the repository root; its stdout."""

    def run(module, *argv) -> str:
        monkeypatch.chdir(project_root())
        monkeypatch.setattr(sys, "argv", [module.__file__, *map(str, argv)])
        assert module.main() in (None, 0)
        return capsys.readouterr().out

    return run


@pytest.fixture
def synth_experiment(tmp_path, data_root):
    """An experiment file on one 4-frame sequence of the fake dataset (split ``test``) with the fake
    oracle detector (the frame's targets jittered by 3 mm, then random grasps) and ``nearest``."""
    from synthetic import FakePlugins

    from tracking_zoo.registry import pm

    plugin = FakePlugins()
    pm.register(plugin, name="tests-benchmarks-fakes")
    path = tmp_path / "synth.yaml"
    path.write_text("{experiment: synth, mode: tracking, splits: [test], seed: 0,\n"
                    " dataset: {name: fake_synth, sequences: 1, frames: 4},\n"
                    " detector: {name: fake_oracle, num_grasps: 16}, tracker: {name: nearest}}\n")
    yield path
    pm.unregister(plugin)
