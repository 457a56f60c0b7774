"""run_executor: builds the plugins by name, writes episodes.csv and summary.json (docs/definitions.md)."""

import csv
import json
from dataclasses import dataclass

import pytest
from omegaconf import OmegaConf

import tracking_zoo as tz
from fakes import FakeDetector, HoldTracker, make_plugin_module
from tracking_zoo.config import validate
from tracking_zoo.errors import ConfigError
from tracking_zoo.eval.executor_runner import run_executor, summarize
from tracking_zoo.runs import RunDir

SUMMARY_KEYS = {"experiment", "executor", "detector", "tracker", "episodes", "successes", "success_rate",
                 "object_switches", "per_object"}


class ScriptedExecutor(tz.Executor):
    """Returns fixed episode records after checking it was handed the built detector and tracker."""

    name = "scripted_test"

    @dataclass
    class Config:
        episodes: int = 2

    def run(self, detector, tracker, run_dir, seed):
        assert isinstance(detector, FakeDetector) and isinstance(tracker, HoldTracker)
        rows = []
        for i, (obj, kind, ok, reason) in enumerate([("cube", "single", True, "success"), ("cube", "single", False, "timeout"),
                                                     ("mug", "multi", True, "success")][: self.cfg.episodes + 1]):
            rows.append({"episode": i, "scene": f"{kind}/{obj}", "kind": kind, "object": obj, "success": ok,
                         "reason": reason, "object_switches": i, "wall_s": 1.5 + i, "recording": ""})
        return rows


def _cfg(**executor):
    return validate(OmegaConf.create({
        "experiment": "executor_test", "mode": "executor", "seed": 3,
        "detector": {"name": "fake_detector"}, "tracker": {"name": "fake_hold"},
        "executor": {"name": "scripted_test", **executor},
    }), {})


def test_run_executor_writes_episodes_and_summary(tmp_path, register_plugin):
    register_plugin(make_plugin_module("tests-exec", register_detectors=[FakeDetector], register_trackers=[HoldTracker],
                                       register_executors=[ScriptedExecutor]))
    run_dir = RunDir(tmp_path / "run")
    summary = run_executor(_cfg(episodes=2), run_dir)
    on_disk = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert on_disk == json.loads(json.dumps(summary))
    assert SUMMARY_KEYS <= set(on_disk)
    assert on_disk["executor"]["name"] == "scripted_test"
    assert on_disk["detector"]["name"] == "fake_detector" and on_disk["tracker"]["name"] == "fake_hold"
    assert (on_disk["episodes"], on_disk["successes"]) == (3, 2)
    assert on_disk["success_rate"] == pytest.approx(2 / 3)
    assert on_disk["object_switches"] == 0 + 1 + 2
    assert on_disk["per_object"] == {"cube": {"episodes": 2, "successes": 1}, "mug": {"episodes": 1, "successes": 1}}
    assert on_disk["by_kind"]["multi"] == {"episodes": 1, "successes": 1, "success_rate": 1.0}
    assert on_disk["reasons"] == {"success": 2, "timeout": 1}
    with open(tmp_path / "run" / "episodes.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["reason"] for r in rows] == ["success", "timeout", "success"]


def test_summary_of_no_episodes_is_well_formed():
    cfg = OmegaConf.create({"detector": {"name": "d"}, "tracker": {"name": "t"}, "executor": {"name": "e"}})
    s = summarize("x", cfg, [])
    assert (s["episodes"], s["successes"], s["success_rate"], s["per_object"]) == (0, 0, 0.0, {})


def test_bad_executor_options_are_config_errors():
    from tz_maniskill import ManiSkillExecutor

    with pytest.raises(ConfigError, match="tick_mode"):
        ManiSkillExecutor(ManiSkillExecutor.Config(tick_mode="sometimes"))
    with pytest.raises(ConfigError, match="executor.motion"):
        ManiSkillExecutor(ManiSkillExecutor.Config(motion="floating"))
    with pytest.raises(ConfigError, match="scenes"):
        ManiSkillExecutor(ManiSkillExecutor.Config(scenes="some"))
    with pytest.raises(ConfigError, match="velocity_window_s"):
        ManiSkillExecutor(ManiSkillExecutor.Config(velocity_window_s=0.0))
