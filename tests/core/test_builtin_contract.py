"""Every built-in plugin loads and passes the plugin contract suite (``tracking_zoo.testing``).

The suite's tests are imported here, so they run over every plugin the registry loaded, the
built-ins included; the last tests show the suite's checks fail on plugins that break the rules.
"""

from dataclasses import dataclass
from importlib import metadata

import pytest

from fakes import HoldTracker
from tracking_zoo import registry
from tracking_zoo.testing.test_plugin_contract import (  # noqa: F401  (collected here)
    test_dataset_names_its_splits,
    test_detector_returns_at_most_m_grasps_best_first,
    test_packaged_defaults_compose,
    test_shape,
    test_summary_keys_are_config_fields,
    test_tracker_answers_for_its_targets_and_reset_starts_afresh,
)


def test_every_builtin_entry_point_loads():
    eps = [ep for ep in metadata.entry_points(group="tracking_zoo") if ep.dist and ep.dist.name == "tracking-zoo"]
    assert eps, "tracking-zoo declares its built-in plugins as entry points"
    failures = [f for f in registry.failed() if f.distribution == "tracking-zoo"]
    assert failures == [], failures
    builtin = {info.name for kind in registry.KINDS for info in registry.available(kind).values()
               if info.distribution == "tracking-zoo"}
    assert {ep.name for ep in eps} <= builtin
    assert all(info.version == metadata.version("tracking-zoo") for kind in registry.KINDS
               for info in registry.available(kind).values() if info.distribution == "tracking-zoo")


class DriftingTracker(HoldTracker):
    """Keeps state across resets: every reset moves its answers further (breaks the warm-up rule)."""

    name = "fake_drifting"
    calls = 0

    def reset(self, frame, detections, targets):
        self.calls += 1
        self.targets = targets.transform(_shift(0.01 * self.calls))


class BadKeys(HoldTracker):
    """Declares a summary key that is not one of its options."""

    name = "fake_bad_keys"
    summary_keys = ("no_such_option",)


def _shift(dx):
    import numpy as np

    T = np.eye(4)
    T[0, 3] = dx
    return T


def _info(cls):
    return registry.PluginInfo("tracker", cls.name, cls, "tests", "0")


def test_the_suite_fails_a_tracker_that_keeps_state_across_resets():
    with pytest.raises(AssertionError, match="afresh"):
        test_tracker_answers_for_its_targets_and_reset_starts_afresh(_info(DriftingTracker))
    test_tracker_answers_for_its_targets_and_reset_starts_afresh(_info(HoldTracker))


def test_the_suite_fails_undeclared_summary_keys_and_a_missing_docstring():
    with pytest.raises(AssertionError):
        test_summary_keys_are_config_fields(_info(BadKeys))

    class NoDoc(HoldTracker):
        name = "fake_no_doc"

        @dataclass
        class Config:
            pass

    NoDoc.__doc__ = None
    with pytest.raises(AssertionError, match="docstring"):
        test_shape(_info(NoDoc))
