from importlib import metadata

import pytest

import tracking_zoo as tz
from tracking_zoo import registry
from tracking_zoo.errors import DuplicatePluginError, PluginError, UnknownPluginError

from fakes import FakeDetector, HoldTracker, make_plugin_module


def test_fake_plugins_are_found(fake_plugins):
    assert registry.get("tracker", "fake_hold") is HoldTracker
    assert registry.get("detector", "fake_detector") is FakeDetector
    assert "fake_hold" in registry.available("tracker")


def test_unregistered_plugins_disappear(register_plugin):
    obj = register_plugin(make_plugin_module("tmp-plugin", register_trackers=[HoldTracker]))
    assert "fake_hold" in registry.available("tracker")
    registry.pm.unregister(obj)
    assert "fake_hold" not in registry.available("tracker")


def test_unknown_name_lists_choices_and_suggests(fake_plugins):
    with pytest.raises(UnknownPluginError) as info:
        registry.get("tracker", "fake_hld")
    msg = str(info.value)
    assert "Did you mean 'fake_hold'?" in msg
    assert "Available trackers:" in msg and "fake_hold" in msg


def test_duplicate_name_names_both_distributions(fake_plugins, register_plugin):
    class Other(HoldTracker):
        pass

    register_plugin(make_plugin_module("second-package", register_trackers=[Other]))
    with pytest.raises(DuplicatePluginError) as info:
        registry.available("tracker")
    assert "tests-fakes" in str(info.value) and "second-package" in str(info.value)


def test_class_without_config_is_rejected(register_plugin):
    class NoConfig(tz.Tracker):
        name = "no_config"

        def reset(self, *a):
            pass

        def update(self, *a):
            pass

    register_plugin(make_plugin_module("bad-package", register_trackers=[NoConfig]))
    with pytest.raises(PluginError, match="Config"):
        registry.available("tracker")


def test_broken_entry_point_is_reported_not_raised(monkeypatch):
    broken = metadata.EntryPoint(name="broken", value="tz_no_such_module_xyz", group="tracking_zoo")
    monkeypatch.setattr(registry.metadata, "entry_points", lambda group: [broken])
    monkeypatch.delenv(registry.ENV_VAR, raising=False)
    registry.reset_for_tests()
    try:
        doc = registry.describe()
        assert doc["tracker"] == []
        assert len(doc["failed"]) == 1
        assert doc["failed"][0]["entry_point"].startswith("broken")
        assert "tz_no_such_module_xyz" in doc["failed"][0]["error"]
    finally:
        monkeypatch.undo()
        registry.reset_for_tests()


@pytest.mark.parametrize("value, expected", [("", set()), ("nearest", {"nearest"}), (" a , b ", {"a", "b"})])
def test_plugin_selection_env(monkeypatch, value, expected):
    # entry points that cannot load: the selected ones are tried (and fail), the others never
    eps = [metadata.EntryPoint(name=n, value=f"tz_no_such_{n}", group="tracking_zoo") for n in ("nearest", "a", "b", "c")]
    monkeypatch.setattr(registry.metadata, "entry_points", lambda group: eps)
    monkeypatch.setenv(registry.ENV_VAR, value)
    registry.reset_for_tests()
    try:
        assert {f.entry_point.split(" ")[0] for f in registry.failed()} == expected
    finally:
        monkeypatch.undo()
        registry.reset_for_tests()


def test_selection_env_limits_entry_points(monkeypatch):
    eps = [
        metadata.EntryPoint(name="one", value="tz_no_such_one", group="tracking_zoo"),
        metadata.EntryPoint(name="two", value="tz_no_such_two", group="tracking_zoo"),
    ]
    monkeypatch.setattr(registry.metadata, "entry_points", lambda group: eps)
    monkeypatch.setenv(registry.ENV_VAR, "two")
    registry.reset_for_tests()
    try:
        assert [f.entry_point.split(" ")[0] for f in registry.failed()] == ["two"]
    finally:
        monkeypatch.undo()
        registry.reset_for_tests()


def test_each_plugin_describes_itself_and_the_oracle_says_it_reads_ground_truth():
    """`tz plugins` (and its JSON) give each plugin's one-line description, its class docstring's first line."""
    registry.reset_for_tests()
    doc = registry.describe(descriptions=True)
    for kind in registry.KINDS:
        for item in doc[kind]:
            assert item["description"], item["name"]
    (oracle,) = [d for d in doc["detector"] if d["name"] == "oracle"]
    assert "READS GROUND TRUTH" in oracle["description"]
