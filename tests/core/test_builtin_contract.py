"""Every built-in plugin loads and keeps the plugin contract (parametrized over the registry, not a list)."""

import dataclasses
from importlib import metadata

import pytest

from tracking_zoo import registry

KIND_FIELDS = {"detector": {"num_grasps"}, "executor": {"episodes"}, "tracker": set(), "dataset": set()}


def test_every_builtin_entry_point_loads():
    eps = [ep for ep in metadata.entry_points(group="tracking_zoo") if ep.dist and ep.dist.name == "tracking-zoo"]
    assert eps, "tracking-zoo declares its built-in plugins as entry points"
    failures = [f for f in registry.failed() if f.distribution == "tracking-zoo"]
    assert failures == [], failures


def _all_plugins():
    return [info for kind in registry.KINDS for info in registry.available(kind).values() if info.distribution == "tracking-zoo"]


@pytest.mark.parametrize("info", _all_plugins(), ids=lambda i: f"{i.kind}:{i.name}")
def test_plugin_shape(info):
    cls = info.cls
    assert cls.__doc__ and cls.__doc__.strip(), f"{info.name} needs a sheet docstring"
    cfg = cls.Config()  # defaults alone must be a valid config
    fields = {f.name for f in dataclasses.fields(cfg)}
    assert KIND_FIELDS[info.kind] <= fields
    assert info.version == metadata.version("tracking-zoo")
