"""``tz track``'s work: a tracker over a user's recorded sequence, through :class:`LiveTracker`.

The run folder (``runs/<experiment>/<stamp>/``) holds ``tracked.npz``
(:mod:`tracking_zoo.live.tracked`), ``latency.csv`` (a row per frame), ``recording.rrd``,
``config.yaml``, ``plugins.json``, ``log.txt`` and, last, ``summary.json``.

Every cloud file is checked before the first frame (:func:`check_bad_frames`). A frame that cannot
be read during the run (a file changed since) is skipped and recorded with ``skip_bad_frames``;
otherwise the run stops there (:class:`StoppedRun`) with ``tracked.npz``, ``latency.csv`` and
``log.txt`` holding every frame before it, and no ``summary.json``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from ..config import build
from ..errors import DataError
from ..experiment import seed_everything
from ..grasps import GraspGroup
from ..progress import track
from ..runs import RunDir
from .config import options
from .recording import LiveRecorder
from .sequence import BadFrame, check_frames, frame_files, read_frames
from .session import LiveTracker
from .tracked import LATENCY_COLUMNS, TrackLog

LATENCY = "latency.csv"
#: Bad files named one by one in the error before a run (the rest are counted).
MAX_NAMED = 5


def _stats(values: list[float]) -> dict:
    v = np.asarray(values, dtype=np.float64)
    return {"mean": float(v.mean()), "p50": float(np.median(v)), "p95": float(np.percentile(v, 95)), "max": float(v.max())}


class StoppedRun(DataError):
    """A ``tz track`` run that stopped at a frame; ``folder`` holds every frame before it."""

    def __init__(self, message: str, folder: Path) -> None:
        super().__init__(message)
        self.folder = folder


def check_bad_frames(folder: str | Path, cfg: DictConfig, skip_bad_frames: bool) -> list[BadFrame]:
    """Check every cloud file of ``folder`` before a run (:func:`tracking_zoo.live.sequence.check_frames`);
    returns the bad ones when ``skip_bad_frames`` may skip them, else a DataError naming each."""
    opts = options(cfg)
    bad = check_frames(folder, opts.max_extent, opts.drop_nonfinite)
    count = len(frame_files(folder))
    lines = "; ".join(b.reason for b in bad[:MAX_NAMED]) + (f"; and {len(bad) - MAX_NAMED} more" if len(bad) > MAX_NAMED else "")
    if bad and not skip_bad_frames:
        raise DataError(f"{len(bad)} of {count} cloud files cannot be used: {lines}. "
                        f"Fix or remove them, or pass --skip-bad-frames to track without them")
    if bad and bad[0].index == 0:
        raise DataError(f"the first cloud file cannot be used and cannot be skipped (the targets are in its "
                        f"camera frame): {bad[0].reason}")
    return bad


def _skip(log: TrackLog, run_dir: RunDir, bad: BadFrame) -> None:
    log.skip(bad.index, bad.file.name, bad.reason)
    run_dir.log(f"skipped frame {bad.index} ({bad.file.name}): {bad.reason}")


def _write_frames(log: TrackLog, run_dir: RunDir) -> list[dict]:
    """``tracked.npz`` and ``latency.csv`` of the frames so far; returns the latency rows."""
    log.write(run_dir.path)
    rows = log.latency_rows()
    run_dir.write_csv(LATENCY, rows, LATENCY_COLUMNS)
    return rows


def track_folder(folder: str | Path, targets: GraspGroup, cfg: DictConfig, run_dir: RunDir,
                 skip_bad_frames: bool = False) -> dict:
    """Track ``targets`` (grasps in the first frame's camera frame, with track ids; e.g.
    :func:`tracking_zoo.live.sequence.read_targets`) through the clouds of ``folder`` with
    ``cfg.detector`` and ``cfg.tracker``; writes the run folder (module docstring) and returns its
    summary. A frame that cannot be read is skipped with ``skip_bad_frames``, else the run stops
    there: :class:`StoppedRun` (any other error also leaves the frames before it written)."""
    opts = options(cfg)
    files = frame_files(folder)
    run_dir.write_config(cfg)
    run_dir.write_plugins()
    seed_everything(opts.seed)
    live = LiveTracker(build("detector", cfg.detector), build("tracker", cfg.tracker),
                       max_extent=opts.max_extent, drop_nonfinite=opts.drop_nonfinite)
    log = TrackLog(targets)
    rec = LiveRecorder(run_dir.recording_path, opts.record_points, opts.seed)
    started = False
    try:
        for path, frame in track(read_frames(folder, opts.max_extent, opts.drop_nonfinite),
                                 f"{cfg.tracker.name} on {Path(folder).name}", total=len(files)):
            if isinstance(frame, BadFrame):
                if skip_bad_frames and started:
                    _skip(log, run_dir, frame)
                    continue
                raise DataError(frame.reason)
            step = live.step(frame) if started else live.start(frame, targets)
            log.add(path.name, step)
            rec.cloud(frame)
            rec.tracked(step.grasps, targets=not started)
            rec.scalars({"detector_ms": step.detector_ms, "tracker_ms": step.tracker_ms, "latency_ms": step.latency_ms})
            started = True
    except BaseException as exc:
        _write_frames(log, run_dir)
        done = f"the {len(log.steps)} frames before it" if log.steps else "no frame"
        run_dir.log(f"stopped at frame file {len(log.steps) + len(log.skipped)}: {exc}; {done} written")
        if isinstance(exc, DataError):
            raise StoppedRun(f"{exc}; stopped there, {done} written to {run_dir.path}", run_dir.path) from None
        raise
    finally:
        rec.close()
    rows = _write_frames(log, run_dir)
    later = rows[1:] or rows  # the first frame is the reset, not a tracking step
    tracked = sum(r["tracked"] for r in rows[1:])
    summary = {
        "experiment": str(cfg.experiment), "folder": str(Path(folder).resolve()), "frames": len(rows),
        "skipped": [f for _, f, _ in log.skipped],
        "targets": len(targets), "target_rows": targets.track_ids.tolist(),
        "detector": {"name": str(cfg.detector.name), "num_grasps": int(cfg.detector.num_grasps)},
        "tracker": {"name": str(cfg.tracker.name)},
        "tracked_share": tracked / (len(targets) * (len(rows) - 1)) if len(rows) > 1 else None,
        "detector_ms": _stats([r["detector_ms"] for r in later]),
        "tracker_ms": _stats([r["tracker_ms"] for r in later]),
        "latency_ms": _stats([r["latency_ms"] for r in later]),
    }
    skipped = f", {len(log.skipped)} skipped" if log.skipped else ""
    run_dir.log(f"{len(rows)} frames{skipped}, {len(targets)} targets, latency {summary['latency_ms']['mean']:.1f} ms/frame (mean after the first)")
    run_dir.write_summary(summary)
    return summary
