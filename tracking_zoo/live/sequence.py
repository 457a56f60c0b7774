"""A user's recorded sequence on disk and the targets chosen for it.

A sequence folder holds one cloud file per frame (any format of :mod:`tracking_zoo.live.clouds`),
taken in name order (zero-pad the numbers: ``frame_0002`` before ``frame_0010``), and optionally:

``timestamps.txt``
    one time in seconds per frame, in the same order (blank lines and ``#`` comments skipped);
    it replaces the files' own timestamps. Without either, frame j is at j s.
``camera_poses.npy``
    (F, 4, 4) world-from-camera poses, one per frame, for clouds that do not hold their own.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataError, InputError
from ..frames import Frame
from ..geometry import check_pose
from ..grasps import GraspGroup
from .clouds import EXTENSIONS, MAX_EXTENT, Cloud, read_cloud, to_frame

TIMESTAMPS = "timestamps.txt"
CAMERA_POSES = "camera_poses.npy"
#: ``GRASPS.npy[:ROWS]``: the path up to the first ``.npy`` followed by ``:`` (rows may hold ``:`` too).
_SPEC = re.compile(r"^(.*?\.npy)(?::(.*))?$", re.IGNORECASE)


def frame_files(folder: str | Path) -> list[Path]:
    """The cloud files of a sequence folder, in name order."""
    folder = Path(folder)
    if not folder.is_dir():
        raise DataError(f"no such sequence folder: {folder}")
    files = sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in EXTENSIONS and p.name != CAMERA_POSES)
    if not files:
        raise DataError(f"{folder}: no cloud files ({', '.join(EXTENSIONS)})")
    return files


def read_timestamps(folder: str | Path, count: int) -> np.ndarray | None:
    """(count,) float64 times from ``timestamps.txt``, or None when there is none."""
    path = Path(folder) / TIMESTAMPS
    if not path.is_file():
        return None
    values = []
    for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        try:
            values.append(float(line))
        except ValueError:
            raise DataError(f"{path}:{n}: not a number: '{line}'") from None
    stamps = np.asarray(values, dtype=np.float64)
    if len(stamps) != count:
        raise DataError(f"{path}: {len(stamps)} timestamps for {count} cloud files")
    if not np.all(np.isfinite(stamps)) or np.any(np.diff(stamps) <= 0):
        raise DataError(f"{path}: timestamps must be finite and increase from frame to frame")
    return stamps


def read_camera_poses(folder: str | Path, count: int) -> np.ndarray | None:
    """(count, 4, 4) poses from ``camera_poses.npy``, or None when there is none."""
    path = Path(folder) / CAMERA_POSES
    if not path.is_file():
        return None
    try:
        poses = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise DataError(f"cannot read {path}: {exc}") from None
    if poses.shape != (count, 4, 4):
        raise DataError(f"{path}: expected shape ({count}, 4, 4) (one pose per cloud file), got {poses.shape}")
    try:
        return check_pose(poses.astype(np.float64), str(path))
    except InputError as exc:
        raise DataError(str(exc)) from None


@dataclass(frozen=True)
class BadFrame:
    """A cloud file of a sequence that cannot be used: its position in the folder, the file, why."""

    index: int
    file: Path
    reason: str


def _read(j: int, path: Path, max_extent: float, drop_nonfinite: bool) -> Cloud | BadFrame:
    try:
        return read_cloud(path, max_extent, drop_nonfinite)
    except DataError as exc:
        return BadFrame(j, path, str(exc))


def check_frames(folder: str | Path, max_extent: float = MAX_EXTENT, drop_nonfinite: bool = False) -> list[BadFrame]:
    """Read every cloud file of ``folder`` as :func:`read_frames` will (existence, format, point count,
    finiteness, extent) and check ``timestamps.txt`` and ``camera_poses.npy``; returns the files
    that cannot be used, in folder order (DataError for the side files, which cannot be skipped)."""
    files = frame_files(folder)
    read_timestamps(folder, len(files))
    read_camera_poses(folder, len(files))
    found = (_read(j, p, max_extent, drop_nonfinite) for j, p in enumerate(files))
    return [b for b in found if isinstance(b, BadFrame)]


def read_frames(folder: str | Path, max_extent: float = MAX_EXTENT,
                drop_nonfinite: bool = False) -> Iterator[tuple[Path, Frame | BadFrame]]:
    """(file, Frame) per cloud file, read lazily; (file, :class:`BadFrame`) for a file that cannot be
    read, its frame number left unused. A frame without a camera pose (in its file or in
    ``camera_poses.npy``) gets the first good frame's, fitted to the table when that one has none."""
    files = frame_files(folder)
    stamps = read_timestamps(folder, len(files))
    poses = read_camera_poses(folder, len(files))
    fallback = None
    for j, path in enumerate(files):
        cloud = _read(j, path, max_extent, drop_nonfinite)
        if isinstance(cloud, BadFrame):
            yield path, cloud
            continue
        pose = poses[j] if poses is not None else fallback
        frame = to_frame(cloud, j, None if stamps is None else float(stamps[j]), pose)
        if fallback is None:
            fallback = frame.camera_pose
        yield path, frame


def parse_rows(spec: str, count: int, where: str) -> np.ndarray:
    """Row numbers (R,) from ``0,3,5``, ``0:4`` (end excluded; ``2:`` to the end) or a mix
    (``0:2,7``), each in [0, count); a range reaching past the end is refused like a row past it."""
    holds = f"the file holds {count} grasps (rows 0..{count - 1})"
    rows: list[int] = []
    for part in spec.split(","):
        part = part.strip()
        try:
            if ":" in part:
                lo_s, _, hi_s = part.partition(":")
                lo, hi = int(lo_s) if lo_s else 0, int(hi_s) if hi_s else count
                if not (0 <= lo <= count and 0 <= hi <= count):
                    raise InputError(f"{where}: rows {part} out of range; {holds}")
                rows.extend(range(lo, hi))
            else:
                rows.append(int(part))
        except ValueError:
            raise InputError(f"{where}: bad row selection '{spec}' (use e.g. 0,3,5 or 0:4)") from None
    bad = [r for r in rows if not 0 <= r < count]
    if bad:
        raise InputError(f"{where}: row {bad[0]} out of range; {holds}")
    if not rows:
        raise InputError(f"{where}: the row selection '{spec}' selects no grasp")
    if len(set(rows)) != len(rows):
        raise InputError(f"{where}: the row selection '{spec}' names a row twice")
    return np.asarray(rows, dtype=np.int64)


def read_targets(spec: str) -> GraspGroup:
    """Targets from ``GRASPS.npy[:ROWS]`` (a ``grasps.npy`` of ``tz detect``, graspnet layout); each
    target's track id is its row number in the file. Without ROWS every row is a target."""
    path, rows = spec, None
    m = _SPEC.match(spec)
    if m and m.group(2) is not None and not Path(spec).is_file():
        path, rows = m.group(1), m.group(2)
    if not Path(path).is_file():
        raise DataError(f"--targets: no such grasp file: {path}")
    grasps = GraspGroup.from_npy(path)
    if len(grasps) == 0:
        raise DataError(f"--targets: {path} holds no grasps")
    idx = np.arange(len(grasps)) if rows is None else parse_rows(rows, len(grasps), f"--targets {spec}")
    return grasps[idx].with_columns(track_ids=idx)
