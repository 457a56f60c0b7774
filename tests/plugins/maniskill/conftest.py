"""Fixtures of the executor tests: the test-only top-down detector, registered through pluggy."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from fakes import make_plugin_module

_spec = importlib.util.spec_from_file_location("maniskill_test_fakes", Path(__file__).with_name("topdown.py"))
maniskill_fakes = importlib.util.module_from_spec(_spec)
sys.modules["maniskill_test_fakes"] = maniskill_fakes
_spec.loader.exec_module(maniskill_fakes)


def _registered(register_plugin, module: str, hook: str, cls: type) -> type:
    """Registers the plugin class ``cls`` under ``hook`` (register_detectors, register_trackers) for one test."""
    register_plugin(make_plugin_module(module, **{hook: [cls]}))
    return cls


@pytest.fixture
def topdown_detector(register_plugin):
    """Registers the ``topdown_test`` detector for one test."""
    return _registered(register_plugin, "tests-maniskill", "register_detectors", maniskill_fakes.TopDownDetector)


@pytest.fixture
def tilting_tracker(register_plugin):
    """Registers the ``tilting_test`` tracker (its target always out of reach) for one test."""
    return _registered(register_plugin, "tests-maniskill-tilting", "register_trackers", maniskill_fakes.TiltingTracker)


@pytest.fixture
def shifted_tracker(register_plugin):
    """Registers the ``shifted_test`` tracker (its target reported 3.5 cm along the closing axis) for one test."""
    return _registered(register_plugin, "tests-maniskill-shifted", "register_trackers", maniskill_fakes.ShiftedTracker)


@pytest.fixture
def rejected_output_detector(register_plugin):
    """Registers the ``rejected_output_test`` detector (every third call's grasps fail validation) for one test."""
    return _registered(register_plugin, "tests-maniskill-rejected", "register_detectors",
                       maniskill_fakes.RejectedOutputDetector)
