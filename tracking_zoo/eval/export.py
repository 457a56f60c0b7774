"""``outputs.npz`` (``eval.export=true``): every frame's outputs and truths of a run, so that
anyone can re-score it with their own tools. Layout: ``docs/data-format.md``, "outputs.npz".

Rows are flat: one per output and one per (frame, target) truth, each naming its
sequence by index into the ``sequence_*`` arrays. ``truth_set_*`` holds, for
every truth row present under the strict protocol, the poses equivalent to it
under its object's symmetry (one pose for an asymmetric object), which the
strict protocol's distance takes the minimum over.

The rows' object id (column 16) is the dataset's own id less its
``exported_object_id_offset`` (:class:`tracking_zoo.interfaces.Dataset`), so a
GraspNet-1Billion export carries graspnetAPI's 0-based model ids.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..frames import SequenceTruth
from ..grasps import GraspGroup
from .published import published_presence

FILE_NAME = "outputs.npz"
FORMAT_VERSION = 2  # 2: object ids less the dataset's offset, recorded in object_id_offset
OBJECT_ID_COLUMN = 16


class OutputsExport:
    """Collects the outputs and truths of a run's sequences; :meth:`write` saves them."""

    def __init__(self, object_id_offset: int = 0) -> None:
        self.object_id_offset = int(object_id_offset)
        self._seqs: list[tuple[str, str, int, int]] = []
        self._out: list[tuple[int, int, np.ndarray, np.ndarray]] = []
        self._truth: list[tuple[int, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        self._sets: list[tuple[np.ndarray, np.ndarray]] = []
        self._truth_rows = 0

    def sequence(self, split: str, name: str, truth: SequenceTruth, revolution_steps: int = 72) -> _SequenceExport:
        """Start a sequence (split, name, its ground truth); returns its per-frame collector."""
        index = len(self._seqs)
        self._seqs.append((split, name, len(truth.frames), len(truth.frames[0].targets)))
        return _SequenceExport(self, index, truth, revolution_steps)

    def arrays(self) -> dict[str, np.ndarray]:
        """The file's arrays (see the module docstring)."""
        def cat(parts: list, dtype, shape: tuple[int, ...]) -> np.ndarray:
            return np.concatenate(parts).astype(dtype) if parts else np.zeros((0, *shape), dtype)

        o, t, s = self._out, self._truth, self._sets
        return {
            "format_version": np.array(FORMAT_VERSION, np.int64),
            "object_id_offset": np.array(self.object_id_offset, np.int64),
            "sequence_split": np.array([x[0] for x in self._seqs], dtype=str),
            "sequence_name": np.array([x[1] for x in self._seqs], dtype=str),
            "sequence_frames": np.array([x[2] for x in self._seqs], np.int64),
            "sequence_targets": np.array([x[3] for x in self._seqs], np.int64),
            "output_sequence": cat([np.full(len(x[2]), x[0]) for x in o], np.int64, ()),
            "output_frame": cat([np.full(len(x[2]), x[1]) for x in o], np.int64, ()),
            "output_track_id": cat([x[2] for x in o], np.int64, ()),
            "output_grasp": self._exported_ids(cat([x[3] for x in o], np.float64, (17,))),
            "truth_sequence": cat([np.full(len(x[2]), x[0]) for x in t], np.int64, ()),
            "truth_frame": cat([np.full(len(x[2]), x[1]) for x in t], np.int64, ()),
            "truth_target": cat([x[2] for x in t], np.int64, ()),
            "truth_grasp": self._exported_ids(cat([x[3] for x in t], np.float64, (17,))),
            "truth_present": cat([x[4] for x in t], bool, ()),
            "truth_has_pose": cat([x[5] for x in t], bool, ()),
            "truth_set_row": cat([x[0] for x in s], np.int64, ()),
            "truth_set_pose": cat([x[1] for x in s], np.float64, (4, 4)),
        }

    def _exported_ids(self, rows: np.ndarray) -> np.ndarray:
        """(N, 17) rows with the object id column less the dataset's offset."""
        if self.object_id_offset:
            rows[:, OBJECT_ID_COLUMN] -= self.object_id_offset
        return rows

    def write(self, folder: str | Path) -> Path:
        """Write ``outputs.npz`` into ``folder`` atomically; returns its path."""
        path = Path(folder) / FILE_NAME
        with atomic_path(path, suffix=".npz") as tmp:
            np.savez_compressed(tmp, **self.arrays())
        return path


class _SequenceExport:
    """Per-frame collector of one sequence (made by :meth:`OutputsExport.sequence`)."""

    def __init__(self, parent: OutputsExport, index: int, truth: SequenceTruth, steps: int) -> None:
        self.parent, self.index, self.truth, self.steps = parent, index, truth, steps
        self.target_objects = truth.frames[0].targets.object_ids

    def add(self, j: int, outputs: GraspGroup) -> None:
        """Add frame ``j``'s outputs (frame 0: the references) and its truths."""
        p = self.parent
        p._out.append((self.index, j, np.asarray(outputs.track_ids), np.asarray(outputs.array)))
        ft = self.truth.frames[j]
        K = len(self.target_objects)
        present = np.asarray(ft.presence, bool)[:K]
        has_pose = published_presence(ft, self.target_objects)
        p._truth.append((self.index, j, np.arange(K), np.asarray(ft.targets.array)[:K], present, has_pose))
        for k in np.nonzero(present & has_pose)[0]:
            poses = self.truth.target_poses(j, int(k), self.steps)
            p._sets.append((np.full(len(poses), p._truth_rows + k), poses))
        p._truth_rows += K
