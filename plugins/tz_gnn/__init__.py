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
    """Target-referenced grasp tracker of the paper (sections 4.2-4.4).

    Inputs: each frame's cloud and detections; the K target grasps at reset.
    State kept: the targets' reference features (computed once), per target a
    bounded memory pool of tracked poses and features, a lost flag.
    Failure modes: a target whose best correspondence score is below
    ``lost_threshold`` is reported lost (absent) until it scores high again.
    Cost per frame: one encoder pass, M + K grasp crops, 2 N_c attention layers
    over (K + context) x M, one small temporal Transformer over K windows.
    """

    name: ClassVar[str] = "gnn"
    Config: ClassVar[type] = TrackerConfig
    TrainConfig: ClassVar[type] = TrainConfig

    def __init__(self, cfg: TrackerConfig) -> None:
        super().__init__(cfg)
        from .tracker import GnnRuntime

        self._rt = GnnRuntime(cfg)

    def reset(self, frame: tz.Frame, detections: tz.Detections, targets: tz.GraspGroup) -> None:
        self._rt.reset(frame, detections, targets)

    def update(self, frame: tz.Frame, detections: tz.Detections) -> tz.GraspGroup:
        return self._rt.update(frame, detections)

    @classmethod
    def train(cls, config: Any) -> Path:
        """Train from the composed ``configs/train/gnn.yaml``; returns the checkpoint path."""
        from .train import train

        return train(config)


@tz.hookimpl
def register_trackers(register):
    register(GnnTracker)


__all__ = ["GnnTracker", "ModelConfig", "TrackerConfig", "TrainConfig"]
