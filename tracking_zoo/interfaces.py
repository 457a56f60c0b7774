"""The four plugin interfaces: Detector, Tracker, Executor, Dataset.

Every plugin class has a class attribute ``name`` (its registry name), a nested
dataclass ``Config`` (its schema and defaults, validated before anything heavy
starts) and ``__init__(self, cfg: Config | None = None)`` (None: the defaults). Heavy imports (torch, open3d,
sapien) belong inside methods or ``__init__``, never at module level, so that
``tz plugins`` stays fast.

Two extension points serve training, so that a plugin never imports another plugin's modules:
a plugin of any kind may be trainable (``TrainConfig`` and ``train``, called by ``tz train``), and
a dataset may offer a training stream (``training_sequence``, ``training_key``): sequences of
generated or recorded frames with their ground truth (:class:`TrainingSequence`, its truth a
:class:`TrainingTruth` of its own), for training code only.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .errors import InputError, PluginError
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
    #: The schema of the ``train:`` block (a dataclass) of a plugin that can be trained; None: it cannot.
    TrainConfig: ClassVar[type | None] = None

    def __init__(self, cfg: Any = None) -> None:
        """Keep ``cfg`` (an instance of ``Config``); None means the defaults, ``Config()``."""
        self.cfg = self.Config() if cfg is None else cfg

    @classmethod
    def train(cls, config: Any) -> Path:
        """Train the plugin's weights; return the checkpoint written.

        :param config:
            The composed experiment (a ``DictConfig``): its plugin block (``tracker:``,
            ``detector:``, ...) validated against ``Config`` and its ``train:`` block validated
            against ``TrainConfig`` by ``tz train`` before this is called. A direct caller (a
            test) may pass a plain config, so an implementation reads its options through
            :func:`tracking_zoo.config.validate_train_block`.
        :returns:
            The path of the checkpoint written, which the plugin's ``Config`` can name to load it.

        .. note::
            Called by ``tz train <kind> FILE`` (never by ``tz run``), on a class whose
            ``TrainConfig`` is a dataclass; the registry refuses a class that sets ``TrainConfig``
            without overriding this method. Training data of another plugin's kind comes through
            the core: a dataset's :meth:`Dataset.training_sequence`, a detector built with
            :func:`tracking_zoo.config.build`. Ground truth is for the loss only; the trained
            plugin at run time still never sees it.
        """
        raise PluginError(f"'{cls.name}' cannot be trained: it declares no TrainConfig and no train method")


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


@dataclass(frozen=True)
class TrainingStream:
    """Which training sequences a dataset is asked for (:meth:`Dataset.training_sequence`).

    objects: the object set the scenes are made of (a training set, never a benchmark split's);
    frames: frames per sequence; seed and name: which stream (another seed or name gives other
    scenes; the same ones give the same sequences, index by index).
    """

    objects: str = "train"
    frames: int = 8
    seed: int = 0
    name: str = "stream"


@dataclass(frozen=True, eq=False)
class TrainingTruth:
    """Ground truth of a :class:`TrainingSequence` (T frames, K objects, N points a frame).

    object_ids (K,) int64 (> 0); object_names: K names, in the order of ``object_ids``;
    object_poses (T, K, 4, 4) float64 camera-from-object, each frame's camera;
    point_object_ids (T, N) integer: the object each observed point lies on (0 = none, the table).
    """

    object_ids: np.ndarray
    object_names: list[str]
    object_poses: np.ndarray
    point_object_ids: np.ndarray


@dataclass(frozen=True, eq=False)
class TrainingSequence:
    """One training sequence of T frames of N points, its observations and (apart) its truth.

    index: its number in the stream; points (T, N, 3) float64 m, each frame's camera frame;
    colors (T, N, 3) uint8; timestamps (T,) s; camera_poses (T, 4, 4) world-from-camera;
    intrinsics (3, 3); image_size (width, height); truth: the :class:`TrainingTruth`, for
    labels and losses only.
    """

    index: int
    points: np.ndarray
    colors: np.ndarray
    timestamps: np.ndarray
    camera_poses: np.ndarray
    intrinsics: np.ndarray
    image_size: tuple[int, int]
    truth: TrainingTruth

    def __len__(self) -> int:
        return len(self.points)

    def frame(self, i: int) -> Frame:
        """Frame ``i`` as a tracker or detector sees it (no truth): float32 points, colours in [0, 1]."""
        return Frame(self.points[i].astype(np.float32), self.colors[i].astype(np.float32) / 255.0,
                     float(self.timestamps[i]), self.intrinsics, self.camera_poses[i], tuple(self.image_size), i)


class Dataset(Plugin):
    """A source of sequences, by split.

    ``prepare(split)`` finds or builds the split's data and returns its folder;
    ``sequences(split)`` returns the split's sequences (lazily loaded). A dataset that can make
    training data overrides ``training_sequence`` and ``training_key``.

    ``exported_object_id_offset``: subtracted from the object id of the 17-column rows the core
    writes (``outputs.npz``), where the dataset's own ids (0: table and background) differ from its
    public convention by a constant: ``graspnet1b`` sets 1, so exports carry graspnetAPI's
    0-based model ids.
    """

    exported_object_id_offset: ClassVar[int] = 0

    @abstractmethod
    def splits(self) -> list[str]:
        """Names of the splits this dataset offers."""

    @abstractmethod
    def prepare(self, split: str, progress: bool = True) -> Path:
        """Make sure the split's data exists (generate or verify); return its folder."""

    @abstractmethod
    def sequences(self, split: str) -> list[Sequence]:
        """The split's sequences, in a fixed order."""

    def training_sequence(self, stream: TrainingStream, index: int) -> TrainingSequence:
        """Sequence ``index`` of a training stream, with its ground truth.

        :param stream:
            Which stream (:class:`TrainingStream`: object set, frames per sequence, seed, name).
        :param index:
            The sequence's number in the stream (0, 1, ...); the same stream and index give the
            same sequence, bit for bit, in every process.
        :returns:
            A :class:`TrainingSequence` of ``stream.frames`` frames.
        :raises PluginError:
            When the dataset offers no training stream (the default), naming the dataset.

        .. note::
            For training code only (``train`` methods and the scripts that make training
            samples): the sequence's truth is what losses and labels are made of. Never hand a
            training sequence's truth to a tracker or detector; :meth:`TrainingSequence.frame`
            gives the observation alone.
        """
        raise PluginError(f"dataset '{self.name}' offers no training stream (Dataset.training_sequence); "
                          "train on one that does, such as moving_synth")

    def training_key(self, stream: TrainingStream) -> dict:
        """What identifies the data of ``stream`` (JSON-ready), for the caches training keeps.

        :param stream: As for :meth:`training_sequence`.
        :returns:
            A dict that changes whenever :meth:`training_sequence` would give other sequences for
            ``stream`` (the generator's revision and configuration, a recording's version); a
            cache of training samples or detections keyed on it stays valid while it is unchanged.
        :raises PluginError: As for :meth:`training_sequence`.
        """
        raise PluginError(f"dataset '{self.name}' offers no training stream (Dataset.training_key)")
