"""The four plugin interfaces: Detector, Tracker, Executor, Dataset.

Every plugin class has a class attribute ``name`` (its registry name), a nested
dataclass ``Config`` (its schema and defaults, validated before anything heavy
starts) and ``__init__(self, cfg: Config | None = None)`` (None: the defaults). Heavy imports (torch, open3d,
sapien) belong inside methods or ``__init__``, never at module level, so that
``tz plugins`` stays fast.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .errors import InputError
from .frames import Frame, Sequence
from .grasps import GraspGroup


@dataclass(frozen=True, eq=False)
class Detections:
    """A detector's output for one frame.

    grasps: M grasps in the camera frame, sorted by descending score.
    seed_features: (M, C) float32 per-grasp features, or None.
    global_feature: (C,) float32 scene feature, or None.
    """

    grasps: GraspGroup
    seed_features: np.ndarray | None = None
    global_feature: np.ndarray | None = None

    def __post_init__(self) -> None:
        # The one place detections enter the harness: a plugin's malformed output fails here,
        # naming the field, not deep inside a tracker.
        if not isinstance(self.grasps, GraspGroup):
            raise InputError(f"Detections.grasps must be a GraspGroup, got {type(self.grasps).__name__}")
        feats, glob = self.seed_features, self.global_feature
        if feats is not None:
            shape = tuple(np.shape(feats))
            if len(shape) != 2 or shape[0] != len(self.grasps):
                raise InputError(f"Detections.seed_features must have shape ({len(self.grasps)}, C), got {shape}")
            if not np.all(np.isfinite(np.asarray(feats))):
                raise InputError("Detections.seed_features contain NaN or inf")
        if glob is not None:
            if np.ndim(glob) != 1:
                raise InputError(f"Detections.global_feature must have shape (C,), got {tuple(np.shape(glob))}")
            if not np.all(np.isfinite(np.asarray(glob))):
                raise InputError("Detections.global_feature contains NaN or inf")


class Plugin(ABC):
    """Common shape of every plugin: ``name``, ``Config``, ``__init__(cfg)``.

    ``summary_keys`` names the ``Config`` fields that a run's ``summary.json`` carries beside the
    plugin's ``name``; None: not declared (see :func:`tracking_zoo.config.plugin_summary`). ``defaults_file`` is the plugin's packaged defaults,
    relative to the folder of the module defining the class (see
    :func:`tracking_zoo.config.packaged_defaults`).
    """

    name: ClassVar[str]
    Config: ClassVar[type]
    summary_keys: ClassVar[tuple[str, ...] | None] = None
    defaults_file: ClassVar[str] = "defaults.yaml"

    def __init__(self, cfg: Any = None) -> None:
        """Keep ``cfg`` (an instance of ``Config``); None means the defaults, ``Config()``."""
        self.cfg = self.Config() if cfg is None else cfg


class Detector(Plugin):
    """Detects grasps in one frame. ``Config`` must have ``num_grasps: int`` (M)."""

    summary_keys: ClassVar[tuple[str, ...] | None] = ("num_grasps",)

    @abstractmethod
    def detect(self, frame: Frame) -> Detections:
        """Return at most ``cfg.num_grasps`` grasps for ``frame``, best first."""


class Tracker(Plugin):
    """Follows K target grasps through a sequence. Never receives ground truth.

    ``reset`` is called with frame 0 of each sequence, its detections and the
    targets (a GraspGroup whose ``track_ids`` name the targets); ``update`` once
    per later frame. ``update`` returns one grasp per target it still tracks,
    with that target's track id; a target that is lost is simply absent from
    the result.

    Warm-up: the runner calls ``reset`` twice on the first sequence of a run,
    once untimed followed by one untimed ``update`` on frame 0 (so imports and
    first-call costs are not timed as per-frame work), and then timed. ``reset`` must therefore start afresh every time,
    dropping all state of an earlier call.
    """

    @abstractmethod
    def reset(self, frame: Frame, detections: Detections, targets: GraspGroup) -> None:
        """Start tracking ``targets`` (given in ``frame``'s camera frame)."""

    @abstractmethod
    def update(self, frame: Frame, detections: Detections) -> GraspGroup:
        """Return the tracked grasps for ``frame`` (a subset of target track ids)."""


class Executor(Plugin):
    """Runs closed-loop episodes with a detector and a tracker; returns one record per episode."""

    @abstractmethod
    def run(self, detector: Detector, tracker: Tracker, run_dir: Path, seed: int) -> list[dict]:
        """Run ``cfg.episodes`` episodes; return one dict per episode (the ``episodes.csv`` rows).

        Each record has at least: ``episode``, ``scene``, ``object``, ``success``
        (bool), ``reason`` (str), ``object_switches`` (int), ``wall_s`` (float).
        """


class Dataset(Plugin):
    """A source of sequences, by split.

    ``prepare(split)`` finds or builds the split's data and returns its folder;
    ``sequences(split)`` returns the split's sequences (lazily loaded).
    """

    @abstractmethod
    def splits(self) -> list[str]:
        """Names of the splits this dataset offers."""

    @abstractmethod
    def prepare(self, split: str, progress: bool = True) -> Path:
        """Make sure the split's data exists (generate or verify); return its folder."""

    @abstractmethod
    def sequences(self, split: str) -> list[Sequence]:
        """The split's sequences, in a fixed order."""
