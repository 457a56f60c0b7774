import textwrap

import pytest
from omegaconf import OmegaConf

from tracking_zoo.config import build, compose, load_sweep
from tracking_zoo.errors import ConfigError

from fakes import HoldTracker


def write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text))
    return path


@pytest.fixture
def experiment(tmp_path, fake_plugins):
    write(tmp_path / "tracker" / "hold.yaml", "tracker: {name: fake_hold, max_jump_m: 0.02}\n")
    return write(
        tmp_path / "experiment" / "exp.yaml",
        """
        include: [../tracker/hold.yaml]
        experiment: demo
        seed: 3
        detector: {name: fake_detector, num_grasps: 7}
        """,
    )


def test_include_then_file_then_overrides(experiment):
    cfg = compose(experiment, ["detector.num_grasps=9"])
    assert cfg.tracker.max_jump_m == 0.02  # from the included file
    assert cfg.tracker.keep is True  # default from the plugin's Config
    assert cfg.detector.num_grasps == 9  # override last
    assert cfg.experiment == "demo" and cfg.seed == 3 and cfg.mode == "tracking"
    assert OmegaConf.is_struct(cfg)


def test_misspelt_plugin_key_names_key_file_and_closest(experiment):
    with pytest.raises(ConfigError) as info:
        compose(experiment, ["tracker.max_jmp_m=0.1"])
    msg = str(info.value)
    assert "tracker.max_jmp_m" in msg and "command line" in msg and "tracker.max_jump_m" in msg


def test_misspelt_key_in_file_names_the_file(tmp_path, fake_plugins):
    path = write(tmp_path / "e.yaml", "tracker: {name: fake_hold, kep: false}\n")
    with pytest.raises(ConfigError) as info:
        compose(path)
    assert str(path) in str(info.value) and "tracker.keep" in str(info.value)


def test_misspelt_top_level_key(tmp_path, fake_plugins):
    path = write(tmp_path / "e.yaml", "sed: 1\n")
    with pytest.raises(ConfigError, match="Did you mean 'seed'"):
        compose(path)


def test_bad_value_type(experiment):
    with pytest.raises(ConfigError, match="detector.num_grasps"):
        compose(experiment, ["detector.num_grasps=lots"])


def test_unknown_plugin_name_is_a_config_error(experiment):
    with pytest.raises(ConfigError, match="Did you mean 'fake_hold'") as info:
        compose(experiment, ["tracker.name=fake_hld"])
    assert "from the command line" in str(info.value)


def test_changing_name_restarts_the_block(tmp_path, fake_plugins, register_plugin):
    from dataclasses import dataclass

    from fakes import make_plugin_module

    class Other(HoldTracker):
        name = "fake_other"

        @dataclass
        class Config:
            gain: float = 1.0

    register_plugin(make_plugin_module("other", register_trackers=[Other]))
    path = write(tmp_path / "e.yaml", "tracker: {name: fake_hold, max_jump_m: 0.3}\n")
    cfg = compose(path, ["tracker.name=fake_other", "tracker.gain=2.0"])
    assert dict(cfg.tracker) == {"name": "fake_other", "gain": 2.0}


def test_build_constructs_with_config_instance(experiment):
    cfg = compose(experiment)
    tracker = build("tracker", cfg.tracker)
    assert isinstance(tracker, HoldTracker)
    assert isinstance(tracker.cfg, HoldTracker.Config) and tracker.cfg.max_jump_m == 0.02


def test_missing_file_and_bad_override(tmp_path, experiment):
    with pytest.raises(ConfigError, match="not found"):
        compose(tmp_path / "nope.yaml")
    with pytest.raises(ConfigError, match="key=value"):
        compose(experiment, ["seed"])


def test_sweep_file(tmp_path, experiment):
    sweep = write(tmp_path / "sweep" / "s.yaml", "sweep: s\nbase: ../experiment/exp.yaml\nvariants:\n  a: []\n  b: [seed=2]\n")
    name, base, variants, common = load_sweep(sweep)
    assert name == "s" and base.resolve() == experiment.resolve() and variants == {"a": [], "b": ["seed=2"]}
    bad = write(tmp_path / "sweep" / "bad.yaml", "base: x.yaml\nvariant: {}\n")
    with pytest.raises(ConfigError, match="Did you mean 'variants'"):
        load_sweep(bad)


def test_plugin_summary_carries_the_declared_keys(register_plugin, fake_plugins):
    from fakes import make_plugin_module
    from tracking_zoo.config import plugin_summary

    class Declaring(HoldTracker):
        """HoldTracker declaring which options summaries carry."""

        name = "fake_declaring"
        summary_keys = ("max_jump_m",)

    register_plugin(make_plugin_module("tests-declaring", register_trackers=[Declaring]))
    block = OmegaConf.create({"name": "fake_declaring", "max_jump_m": 0.02, "keep": False})
    assert plugin_summary("tracker", block) == {"name": "fake_declaring", "max_jump_m": 0.02}
    detector = OmegaConf.create({"name": "fake_detector", "num_grasps": 7})
    assert plugin_summary("detector", detector) == {"name": "fake_detector", "num_grasps": 7}
    undeclared = OmegaConf.create({"name": "fake_hold", "refine": True, "keep": True})
    assert plugin_summary("tracker", undeclared) == {"name": "fake_hold"}  # nothing declared, nothing carried
    assert plugin_summary("tracker", OmegaConf.create({"name": "nobody"})) == {"name": "nobody"}
    gnn = OmegaConf.create({"name": "gnn", "refine": False, "global_features": True, "num_threads": 1})
    assert plugin_summary("tracker", gnn) == {"name": "gnn", "refine": False, "global_features": True}


def test_plugin_defaults_come_from_the_package():
    from tracking_zoo.config import load_file, packaged_defaults
    from tracking_zoo.paths import project_root

    path = packaged_defaults("tracker", "nearest")
    assert path is not None and path.name == "defaults.yaml" and path.parent.name == "tz_nearest"
    assert packaged_defaults("tracker", "no_such_tracker") is None
    by_name = load_file("tracker:nearest")
    legacy = load_file(project_root() / "configs" / "tracker" / "nearest.yaml")  # moved: read from the package
    assert by_name == legacy and by_name.tracker.name == "nearest" and "max_cost" in by_name.tracker


def test_include_by_plugin_name_and_name_change_restart(tmp_path):
    exp = write(tmp_path / "exp.yaml", "include: ['tracker:pose6d']\nexperiment: x\n")
    cfg = compose(exp, ["tracker.name=nearest"])
    assert cfg.tracker.name == "nearest" and "icp_dist" not in cfg.tracker and "max_cost" in cfg.tracker
    with pytest.raises(ConfigError, match="ships no defaults"):
        compose(write(tmp_path / "bad.yaml", "include: ['tracker:no_such_tracker']\n"))


def test_dict_override_without_spaces_reads_as_a_mapping():
    from tracking_zoo.paths import project_root

    quickstart = project_root() / "configs" / "experiment" / "quickstart.yaml"
    cfg = compose(quickstart, ["dataset.name=graspnet1b", "dataset.splits={seen:[100,100]}", "splits=[seen]"])
    assert list(cfg.dataset.splits.seen) == [100, 100]  # was: internal error: ScannerError


@pytest.mark.parametrize("override, key", [("seed={a:[1,2]", "'seed'"), ("experiment=${oc.env:TZ_TEST_UNSET_VARIABLE}", "'experiment'")])
def test_errors_raised_under_omegaconf_name_the_key(experiment, override, key):
    with pytest.raises(ConfigError, match=key) as exc:  # a yaml error, a resolver's KeyError
        compose(experiment, [override])
    assert "full_key" not in str(exc.value)
