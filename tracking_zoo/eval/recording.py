"""Rerun recordings of tracking runs (rerun-sdk 0.41) and the side-by-side
comparison of several runs.

Entity layout of one run's ``recording.rrd`` (timeline ``frame``):
``/<split>/<sequence>/cloud`` (subsampled points with colours),
``/<split>/<sequence>/reference`` (frame-0 references, grey),
``/<split>/<sequence>/truth`` (ground truth of present targets, green),
``/<split>/<sequence>/tracked`` (the tracker's outputs, orange, labelled by track id),
``/metrics/<split>/<sequence>/<name>`` (per-frame scalars).
Grasps are drawn as gripper outlines (line strips).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_path
from ..conventions import FINGER_LENGTH
from ..grasps import GraspGroup

COLORS = {"reference": (160, 160, 160), "truth": (40, 200, 60), "tracked": (255, 140, 0)}


def gripper_strips(grasps: GraspGroup) -> list[np.ndarray]:
    """Two line strips per grasp (the U of fingers and base; the approach stem), in the grasps' frame."""
    strips = []
    for T, w, d in zip(grasps.poses, grasps.widths, grasps.depths):
        R, t = T[:3, :3], T[:3, 3]
        base = d - FINGER_LENGTH
        u = np.array([[d, -w / 2, 0], [base, -w / 2, 0], [base, w / 2, 0], [d, w / 2, 0]])
        stem = np.array([[base, 0, 0], [base - 0.04, 0, 0]])
        strips.append((u @ R.T + t).astype(np.float32))
        strips.append((stem @ R.T + t).astype(np.float32))
    return strips


class Recorder:
    """Writes one run's ``recording.rrd``; call :meth:`close` at the end."""

    def __init__(self, path: Path, application_id: str = "tracking_zoo", max_points: int = 2000, seed: int = 0) -> None:
        import rerun as rr

        self._rr = rr
        self.path = Path(path)
        self.max_points = max_points
        self.rng = np.random.default_rng(seed)
        self.rec = rr.RecordingStream(application_id, recording_id=f"{application_id}-{self.path.parent.name}")
        self._tmp = self.path.with_name(f".{self.path.name}.tmp")
        self.rec.save(str(self._tmp))
        self.origins: list[str] = []

    def _grasps(self, entity: str, grasps: GraspGroup, kind: str) -> None:
        rr = self._rr
        strips = gripper_strips(grasps)
        labels = [str(int(i)) for i in grasps.track_ids for _ in range(2)]
        self.rec.log(entity, rr.LineStrips3D(strips, colors=[COLORS[kind]] * len(strips), labels=labels or None))

    def frame(self, split: str, sequence: str, j: int, points: np.ndarray, colors: np.ndarray,
              references: GraspGroup | None, truth: GraspGroup, tracked: GraspGroup, scalars: dict[str, float]) -> None:
        """Log frame ``j`` of a sequence: the cloud, grasps and per-frame metrics."""
        rr = self._rr
        origin = f"/{split}/{sequence}"
        if origin not in self.origins:
            self.origins.append(origin)
        self.rec.set_time("frame", sequence=j)
        n = len(points)
        idx = self.rng.choice(n, self.max_points, replace=False) if n > self.max_points else np.arange(n)
        self.rec.log(f"{origin}/cloud", rr.Points3D(points[idx], colors=colors[idx], radii=0.002))
        if references is not None:
            self._grasps(f"{origin}/reference", references, "reference")
        self._grasps(f"{origin}/truth", truth, "truth")
        self._grasps(f"{origin}/tracked", tracked, "tracked")
        for name, value in scalars.items():
            if value is not None and np.isfinite(value):
                self.rec.log(f"/metrics/{split}/{sequence}/{name}", rr.Scalars(float(value)))

    def close(self) -> Path:
        """Flush, finish the file and move it into place; returns its path."""
        import os

        self.rec.flush()
        self.rec.disconnect()
        os.replace(self._tmp, self.path)
        return self.path


def entity_paths(path: Path) -> list[str]:
    """The entity paths of the first recording in an ``.rrd`` file (for tests and checks)."""
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    recs = reader.recordings()
    if not recs:
        return []
    return sorted({c.entity_path for c in reader.stream(store=recs[0])})


def prefixed_chunks(recordings: dict[str, Path]) -> Iterator[tuple[str, str, Any]]:
    """Chunks of the first recording in each ``.rrd``, re-prefixed under ``/<name>``.

    Yields (name, original entity path, re-prefixed chunk); recording
    properties (``/__...``) and missing files are skipped.
    """
    from rerun.chunk import RrdReader

    for name, path in recordings.items():
        if not Path(path).is_file():
            continue
        reader = RrdReader(str(path))
        stores = reader.recordings()
        if not stores:
            continue
        for chunk in reader.stream(store=stores[0]):
            if not chunk.entity_path.startswith("/__"):
                yield name, chunk.entity_path, chunk.with_entity_path(f"/{name}{chunk.entity_path}")


def write_chunks(chunks: Iterable[Any], out: Path, application_id: str, recording_id: str, blueprint: Any = None) -> Path:
    """Write chunks as one recording to ``out`` (temp + rename), with an optional default blueprint."""
    import rerun as rr

    rec = rr.RecordingStream(application_id, recording_id=recording_id)
    with atomic_path(out, suffix=".rrd") as tmp:
        rec.save(str(tmp), default_blueprint=blueprint)
        for chunk in chunks:
            rec.send_chunks(chunk)
        rec.flush()
        rec.disconnect()
    return out


def compare(recordings: dict[str, Path], out: Path, application_id: str = "tracking_zoo_compare") -> Path:
    """Merge runs' recordings into one, each under ``/<name>``, with a blueprint that shows
    the first recorded sequence of every run side by side and the metrics below.

    ``recordings``: {variant name: recording.rrd}; missing files are skipped.
    """
    import rerun.blueprint as rrb

    origins: dict[str, str] = {}
    chunks: list[Any] = []
    for name, ep, chunk in prefixed_chunks(recordings):
        chunks.append(chunk)
        if name not in origins and ep.endswith("/cloud"):
            origins[name] = f"/{name}{ep[: -len('/cloud')]}"
    views = [rrb.Spatial3DView(origin=origin, name=name) for name, origin in origins.items()]
    metrics = rrb.TimeSeriesView(origin="/", contents=[f"/{n}/metrics/**" for n in recordings], name="metrics")
    blueprint = rrb.Blueprint(rrb.Vertical(rrb.Horizontal(*views) if views else rrb.Spatial3DView(origin="/"), metrics))
    return write_chunks(chunks, out, application_id, f"{application_id}-{out.parent.name}", blueprint)
