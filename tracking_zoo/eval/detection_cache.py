"""A cache of detections per (detector config, dataset split config), shared by
every run whose detector and data are the same (variants that differ only in
the tracker reuse it).

Layout: ``$TRACKING_ZOO_DATA/detections/<detector name>-<key>/<sequence>.npz``,
where ``key`` hashes the resolved detector block and the dataset block reduced
to the one split (the other splits' settings do not change this split's data).
Each file holds every frame's grasps (N_j, 17), optional seed features and
global feature, and the detector's measured time per frame, so a run that
reads the cache still reports the detector's real cost. Files are written to a
temp name and renamed, so a reader never sees half a file.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..grasps import GraspGroup
from ..interfaces import Detections
from ..paths import data_root

FORMAT_VERSION = 1


def _plain(block: Any) -> Any:
    from omegaconf import DictConfig, ListConfig, OmegaConf

    if isinstance(block, (DictConfig, ListConfig)):
        return OmegaConf.to_container(block, resolve=True)
    return block


def split_block(dataset_block: Mapping, split: str) -> dict:
    """The dataset block with ``splits`` reduced to ``split`` (when it has such a mapping)."""
    block = dict(_plain(dataset_block))
    splits = block.get("splits")
    if isinstance(splits, Mapping):
        block["splits"] = {split: splits.get(split)}
    block["__split__"] = split
    return block


def cache_key(detector_block: Mapping, dataset_block: Mapping, split: str) -> str:
    """A 16-hex-digit hash of the detector config and the split's dataset config."""
    doc = {"detector": _plain(detector_block), "dataset": split_block(dataset_block, split), "v": FORMAT_VERSION}
    return hashlib.sha256(json.dumps(doc, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)


class DetectionCache:
    """Detections of one detector configuration on one split of one dataset config."""

    def __init__(self, detector_block: Mapping, dataset_block: Mapping, split: str, root: Path | None = None) -> None:
        det = _plain(detector_block)
        self.key = cache_key(det, dataset_block, split)
        self.folder = (root or data_root() / "detections") / f"{_safe(str(det.get('name', 'detector')))}-{self.key}" / _safe(split)
        self._manifest = {"format_version": FORMAT_VERSION, "detector": det, "dataset": split_block(dataset_block, split)}

    def path(self, sequence: str) -> Path:
        """The cache file of one sequence."""
        return self.folder / f"{_safe(sequence)}.npz"

    def load(self, sequence: str, num_frames: int) -> tuple[list[Detections], list[float]] | None:
        """The cached detections and detector ms of every frame, or None (missing, other length, unreadable)."""
        path = self.path(sequence)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as z:
                if int(z["format_version"]) != FORMAT_VERSION or int(z["num_frames"]) != num_frames:
                    return None
                ms = [float(v) for v in z["ms"]]
                out = []
                for j in range(num_frames):
                    feats = z[f"features_{j}"] if f"features_{j}" in z else None
                    glob = z[f"global_{j}"] if f"global_{j}" in z else None
                    out.append(Detections(GraspGroup(z[f"grasps_{j}"]), feats, glob))
        except (OSError, ValueError, KeyError):
            return None  # a damaged file is recomputed, not trusted
        return out, ms

    def save(self, sequence: str, detections: list[Detections], ms: list[float]) -> Path:
        """Store one sequence's detections atomically; returns the file."""
        self.folder.mkdir(parents=True, exist_ok=True)
        manifest = self.folder / "MANIFEST.json"
        if not manifest.is_file():
            _atomic(manifest, lambda fh: fh.write(json.dumps(self._manifest, indent=2, default=str).encode()))
        arrays: dict[str, np.ndarray] = {
            "format_version": np.array(FORMAT_VERSION),
            "num_frames": np.array(len(detections)),
            "ms": np.asarray(ms, dtype=np.float64),
        }
        for j, d in enumerate(detections):
            arrays[f"grasps_{j}"] = d.grasps.array
            if d.seed_features is not None:
                arrays[f"features_{j}"] = np.asarray(d.seed_features)
            if d.global_feature is not None:
                arrays[f"global_{j}"] = np.asarray(d.global_feature)
        path = self.path(sequence)
        _atomic(path, lambda fh: np.savez(fh, **arrays))
        return path


def _atomic(path: Path, write) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
