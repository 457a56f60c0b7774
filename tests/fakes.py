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


class ScoredDetector(tz.Detector):
    """``num_grasps`` grasps scoring 1.0 down to 0.0, seed features equal to their scores; each
    rotation's first column scaled by 1 + ``off`` (max |R^T R - I| about 2 off: a network's
    float32 round-off)."""

    name = "scored_detector"

    @dataclass
    class Config:
        num_grasps: int = 6
        off: float = 0.0

    def detect(self, frame: tz.Frame) -> tz.Detections:
        n = self.cfg.num_grasps
        scores = np.linspace(1.0, 0.0, n)
        R = np.repeat(np.eye(3)[None], n, axis=0)
        R[:, :, 0] *= 1 + self.cfg.off
        t = np.arange(n)[:, None] * np.array([0.01, 0.0, 0.0]) + [0.0, 0.0, 0.5]
        g = tz.GraspGroup.from_parts(R, t, scores=scores)
        return tz.Detections(g, scores[:, None].astype(np.float32), np.ones(4, np.float32))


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
