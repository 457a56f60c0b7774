"""Shared fixtures: fake plugins registered through the real pluggy manager."""

from __future__ import annotations

import pytest

from fakes import FakeDetector, HoldTracker, make_plugin_module
from tracking_zoo import registry


@pytest.fixture
def register_plugin():
    """Register plugin objects for one test; unregisters them afterwards."""
    registered = []

    def _register(obj, name=None):
        registry.pm.register(obj, name=name or obj.__name__)
        registered.append(obj)
        return obj

    yield _register
    for obj in registered:
        if registry.pm.is_registered(obj):
            registry.pm.unregister(obj)


@pytest.fixture
def fake_plugins(register_plugin):
    """FakeDetector and HoldTracker, registered."""
    return register_plugin(
        make_plugin_module("tests-fakes", register_detectors=[FakeDetector], register_trackers=[HoldTracker])
    )


@pytest.fixture
def data_root(tmp_path, monkeypatch):
    """A private TRACKING_ZOO_DATA for the test."""
    root = tmp_path / "tz-data"
    monkeypatch.setenv("TRACKING_ZOO_DATA", str(root))
    return root
