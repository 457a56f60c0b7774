"""The detect + track loop for a live camera: :class:`LiveTracker`.

The same loop as ``tz run``'s (:mod:`tracking_zoo.eval.runner`) without ground truth: every frame
is detected, then the tracker's ``reset`` (first frame) or ``update`` (later frames) is called,
each timed on its own. As in ``tz run``, the first detection, the first ``reset`` and a first
``update`` (on the first frame) are done once untimed before the timed calls, so that import and
first-call costs are not counted as latency (``gnn``'s first update cost seconds more than the
next ones), and a robot does not wait for them in its first tracked frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError, PluginError
from ..frames import Frame
from ..grasps import GraspGroup
from ..interfaces import Detections, Detector, Tracker
from ..timing import timed
from .clouds import MAX_EXTENT, make_cloud, to_frame


@dataclass(frozen=True, eq=False)
class Step:
    """One frame's result.

    frame: the observation as the plugins saw it; grasps: one grasp per target still tracked,
    with the target's track id (the targets themselves on the first frame); detections: the
    detector's output; detector_ms, tracker_ms: the two stages' wall times.
    """

    frame: Frame
    grasps: GraspGroup
    detections: Detections
    detector_ms: float
    tracker_ms: float

    @property
    def latency_ms(self) -> float:
        """Detection plus tracking time of this frame (ms)."""
        return self.detector_ms + self.tracker_ms


class LiveTracker:
    """Tracks target grasps through frames handed in one at a time.

    ``start(observation, targets)`` with the first frame, then ``step(observation)`` per frame;
    each returns a :class:`Step`. An observation is a :class:`Frame` or a camera-frame point
    array (N, 3) in metres (then ``colors``, ``timestamp`` and ``camera_pose`` may be given; a
    missing camera pose is fitted to the table once, on the first frame, and kept). The tracker
    never sees anything but the frames, their detections and the targets.
    """

    def __init__(self, detector: Detector, tracker: Tracker, *, warmup: bool = True,
                 max_extent: float = MAX_EXTENT, drop_nonfinite: bool = False) -> None:
        self.detector, self.tracker = detector, tracker
        self.warmup = warmup
        self.max_extent, self.drop_nonfinite = max_extent, drop_nonfinite
        self.camera_pose: np.ndarray | None = None
        self.index = -1
        self.targets: GraspGroup | None = None

    @classmethod
    def from_config(cls, overrides: list[str] | None = None, **kwargs) -> LiveTracker:
        """Build the detector and tracker from ``key=value`` overrides (``detector.name=...``,
        ``tracker.name=...``, their options; defaults: antipodal and gnn with their defaults)."""
        from ..config import build
        from ..experiment import seed_everything
        from .config import compose_live

        cfg = compose_live(overrides)
        seed_everything(int(cfg.seed))
        kwargs.setdefault("max_extent", float(cfg.max_extent))
        kwargs.setdefault("drop_nonfinite", bool(cfg.drop_nonfinite))
        return cls(build("detector", cfg.detector), build("tracker", cfg.tracker), **kwargs)

    def frame(self, observation: Frame | np.ndarray, colors: np.ndarray | None = None, timestamp: float | None = None,
              camera_pose: np.ndarray | None = None) -> Frame:
        """The next :class:`Frame` for an observation (see the class docstring); a Frame is kept as given."""
        if isinstance(observation, Frame):
            return observation
        index = self.index + 1
        cloud = make_cloud(observation, colors, camera_pose=camera_pose, where=f"frame {index}",
                           max_extent=self.max_extent, drop_nonfinite=self.drop_nonfinite)
        return to_frame(cloud, index, timestamp, self.camera_pose)

    def start(self, observation: Frame | np.ndarray, targets: GraspGroup, **frame_fields) -> Step:
        """Start tracking ``targets`` (grasps in this first frame's camera frame; track ids kept,
        0..K-1 when they have none). ``frame_fields``: colors, timestamp, camera_pose."""
        if not isinstance(targets, GraspGroup) or len(targets) == 0:
            raise InputError("LiveTracker.start: targets must be a non-empty GraspGroup")
        if np.all(targets.track_ids < 0):
            targets = targets.with_columns(track_ids=np.arange(len(targets)))
        if len(np.unique(targets.track_ids)) != len(targets) or np.any(targets.track_ids < 0):
            raise InputError("LiveTracker.start: targets need distinct track ids >= 0")
        self.index = -1
        self.camera_pose = None
        frame = self.frame(observation, **frame_fields)
        self.camera_pose = frame.camera_pose
        if self.warmup:
            self.detector.detect(frame)
        dets, det_ms = timed(self.detector.detect, frame)
        if self.warmup:  # untimed; the timed reset starts afresh (a tracker's reset forgets everything before it)
            self.tracker.reset(frame, dets, targets)
            self.tracker.update(frame, dets)
        _, trk_ms = timed(self.tracker.reset, frame, dets, targets)
        self.index, self.targets = frame.index, targets
        return Step(frame, targets, dets, det_ms, trk_ms)

    def step(self, observation: Frame | np.ndarray, **frame_fields) -> Step:
        """Track the targets into the next frame; ``frame_fields``: colors, timestamp, camera_pose."""
        if self.targets is None:
            raise InputError("LiveTracker.step before start: call start(frame, targets) first")
        frame = self.frame(observation, **frame_fields)
        dets, det_ms = timed(self.detector.detect, frame)
        out, trk_ms = timed(self.tracker.update, frame, dets)
        if not isinstance(out, GraspGroup):
            raise PluginError(f"tracker {type(self.tracker).__name__}.update returned {type(out).__name__}, expected a GraspGroup")
        self.index = frame.index
        return Step(frame, out, dets, det_ms, trk_ms)
