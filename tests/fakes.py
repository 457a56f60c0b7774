"""Fake plugins for tests, registered through fixtures in conftest.py."""

from __future__ import annotations

import types
from dataclasses import dataclass

import numpy as np

import tracking_zoo as tz


class FakeDetector(tz.Detector):
    """Returns the same fixed grasps for every frame."""

    name = "fake_detector"

    @dataclass
    class Config:
        num_grasps: int = 4

    def detect(self, frame: tz.Frame) -> tz.Detections:
        R = np.repeat(np.eye(3)[None], self.cfg.num_grasps, axis=0)
        t = np.arange(self.cfg.num_grasps)[:, None] * np.array([0.1, 0.0, 0.0])
        return tz.Detections(tz.GraspGroup.from_parts(R, t))


class HoldTracker(tz.Tracker):
    """Outputs the targets unchanged in every frame."""

    name = "fake_hold"

    @dataclass
    class Config:
        max_jump_m: float = 0.05
        keep: bool = True

    def reset(self, frame, detections, targets):
        self.targets = targets

    def update(self, frame, detections):
        return self.targets


def make_plugin_module(name: str, **hooks) -> types.SimpleNamespace:
    """A plugin object whose attributes are hookimpls calling ``register`` with the given classes."""
    ns = types.SimpleNamespace(__name__=name)
    for hook, classes in hooks.items():

        def impl(register, _classes=classes):
            for cls in _classes:
                register(cls)

        setattr(ns, hook, tz.hookimpl(impl))
    return ns
