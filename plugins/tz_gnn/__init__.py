"""The ``gnn`` tracker: grasp correspondence by an attentional GNN + memory-augmented refinement.

Light module: the class definition and the hookimpl only; torch code lives in
the submodules and is imported when a tracker is built or trained.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import tracking_zoo as tz

from .settings import ModelConfig, TrackerConfig, TrainConfig


class GnnTracker(tz.Tracker):
    """Target-referenced grasp tracker built on the paper's network (sections 4.2-4.4).

    Inputs: each frame's cloud and detections; the K target grasps at reset.
    State kept: the targets' reference features (computed once), per target a
    bounded memory pool of tracked poses and features (``tracker.refiner.kind=memory``), and
    the pipeline's own state (``tracker.pipeline``: ``hybrid``, the default, keeps each target's last
    estimate; ``pick``, the paper's, its last pick).
    Failure modes: a target the pipeline does not find this frame is absent from
    the output (lost) until it is found again.
    Cost per frame: one encoder pass, the crops of the grasps looked at, 2 N_c
    attention layers, one small temporal Transformer over K windows (and, in
    ``hybrid``, one ICP per target).
    """

    name: ClassVar[str] = "gnn"
    Config: ClassVar[type] = TrackerConfig
    TrainConfig: ClassVar[type] = TrainConfig
    summary_keys: ClassVar[tuple[str, ...]] = ("refine", "global_features")

    def __init__(self, cfg: TrackerConfig) -> None:
        super().__init__(cfg)
        from .hybrid import HybridRuntime
        from .pick import PickRuntime

        self._rt = {"hybrid": HybridRuntime, "pick": PickRuntime}[cfg.pipeline](cfg)

    def reset(self, frame: tz.Frame, detections: tz.Detections, targets: tz.GraspGroup) -> None:
        self._rt.reset(frame, detections, targets)

    def update(self, frame: tz.Frame, detections: tz.Detections) -> tz.GraspGroup:
        return self._rt.update(frame, detections)

    @property
    def last_scores(self):
        """(K,) each target's score in the last update, in the reset's target order (the pick's
        correspondence score, or the hybrid's vote count / ICP fitness; 0 or below when not found)."""
        return self._rt.last_scores

    @property
    def manifest(self) -> dict:
        """The loaded checkpoint's manifest ({} with random weights)."""
        return self._rt.manifest

    @classmethod
    def train(cls, config: Any) -> Path:
        """Train from the composed ``configs/train/gnn.yaml``; returns the checkpoint path."""
        from .train import train

        return train(config)


@tz.hookimpl
def register_trackers(register):
    register(GnnTracker)


__all__ = ["GnnTracker", "ModelConfig", "TrackerConfig", "TrainConfig"]
