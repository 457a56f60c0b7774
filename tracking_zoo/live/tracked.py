"""``tracked.npz``: every frame's tracked grasps of ``tz track``, and the per-frame latency.

Layout (flat rows, as ``outputs.npz`` of ``tz run``; grasps in graspnet's 17-column layout, each
in its own frame's camera frame):

``format_version`` ()
    int64, 2 (1 had no ``frame_index`` and ``skipped_*``).
``frame_index`` (F,), ``frame_file`` (F,), ``frame_timestamp`` (F,)
    int64, str, float64 s: each tracked frame's position in the folder, its cloud file and time.
``detector_ms``, ``tracker_ms``, ``latency_ms`` (F,)
    float64: each frame's detection and tracking times and their sum.
``num_detections`` (F,)
    int64: grasps the detector gave.
``target_track_id`` (K,), ``target_grasp`` (K, 17)
    int64, float64: the targets (track id = row in the ``--targets`` file).
``output_frame`` (R,), ``output_track_id`` (R,), ``output_grasp`` (R, 17)
    int64, int64, float64: one row per tracked grasp (``output_frame``: the frame's position in the
    folder); the first frame's outputs are the targets; a target the tracker lost in a frame has
    no row there.
``skipped_index`` (S,), ``skipped_file`` (S,), ``skipped_reason`` (S,)
    int64, str, str: the cloud files ``--skip-bad-frames`` skipped, and why.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..conventions import GRASP_ARRAY_LEN
from ..grasps import GraspGroup
from .session import Step

FILE_NAME = "tracked.npz"
FORMAT_VERSION = 2
LATENCY_COLUMNS = ["frame", "file", "timestamp", "detections", "tracked", "detector_ms", "tracker_ms", "latency_ms"]


class TrackLog:
    """Collects a sequence's steps; :meth:`write` saves ``tracked.npz``."""

    def __init__(self, targets: GraspGroup) -> None:
        self.targets = targets
        self.files: list[str] = []
        self.steps: list[Step] = []
        self.skipped: list[tuple[int, str, str]] = []

    def add(self, file: str, step: Step) -> None:
        """Add one frame's step (``file``: its cloud file's name)."""
        self.files.append(file)
        self.steps.append(step)

    def skip(self, index: int, file: str, reason: str) -> None:
        """Record a frame left out: its position in the folder, its file's name, why."""
        self.skipped.append((index, file, reason))

    def latency_rows(self) -> list[dict]:
        """One row per frame (:data:`LATENCY_COLUMNS`)."""
        return [{"frame": s.frame.index, "file": f, "timestamp": s.frame.timestamp, "detections": len(s.detections.grasps),
                 "tracked": len(s.grasps), "detector_ms": s.detector_ms, "tracker_ms": s.tracker_ms,
                 "latency_ms": s.latency_ms} for f, s in zip(self.files, self.steps)]

    def arrays(self) -> dict[str, np.ndarray]:
        """The file's arrays (module docstring)."""
        s = self.steps
        out = [x.grasps for x in s]
        return {
            "format_version": np.array(FORMAT_VERSION, np.int64),
            "frame_index": np.array([x.frame.index for x in s], np.int64),
            "frame_file": np.array(self.files, dtype=str),
            "frame_timestamp": np.array([x.frame.timestamp for x in s], np.float64),
            "detector_ms": np.array([x.detector_ms for x in s], np.float64),
            "tracker_ms": np.array([x.tracker_ms for x in s], np.float64),
            "latency_ms": np.array([x.latency_ms for x in s], np.float64),
            "num_detections": np.array([len(x.detections.grasps) for x in s], np.int64),
            "target_track_id": np.asarray(self.targets.track_ids, np.int64),
            "target_grasp": np.asarray(self.targets.array, np.float64),
            "output_frame": np.concatenate([np.full(len(g), x.frame.index, np.int64) for g, x in zip(out, s)] or [np.zeros(0, np.int64)]),
            "output_track_id": np.concatenate([g.track_ids for g in out] or [np.zeros(0, np.int64)]).astype(np.int64),
            "output_grasp": np.concatenate([g.array for g in out] or [np.zeros((0, GRASP_ARRAY_LEN))]).astype(np.float64),
            "skipped_index": np.array([k[0] for k in self.skipped], np.int64),
            "skipped_file": np.array([k[1] for k in self.skipped], dtype=str),
            "skipped_reason": np.array([k[2] for k in self.skipped], dtype=str),
        }

    def write(self, folder: str | Path) -> Path:
        """Write ``tracked.npz`` into ``folder`` atomically; returns its path."""
        path = Path(folder) / FILE_NAME
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez_compressed(tmp, **self.arrays())
        return path


def load_tracked(path: str | Path) -> dict[int, GraspGroup]:
    """``{frame position in the folder: GraspGroup}`` (track ids set) of the tracked frames of a
    ``tracked.npz`` (format 1 or 2)."""
    with np.load(path, allow_pickle=False) as z:
        frames, ids, rows = z["output_frame"], z["output_track_id"], z["output_grasp"]
        index = z["frame_index"] if "frame_index" in z.files else np.arange(len(z["frame_file"]))
    return {int(j): GraspGroup(rows[frames == j], ids[frames == j]) for j in index}
