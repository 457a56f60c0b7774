"""``tz track``'s work: a tracker over a user's recorded sequence, through :class:`LiveTracker`.

The run folder (``runs/<experiment>/<stamp>/``) holds ``tracked.npz``
(:mod:`tracking_zoo.live.tracked`), ``latency.csv`` (a row per frame), ``recording.rrd``,
``config.yaml``, ``plugins.json``, ``log.txt`` and, last, ``summary.json``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from omegaconf import DictConfig

from ..config import build
from ..experiment import seed_everything
from ..grasps import GraspGroup
from ..progress import track
from ..runs import RunDir
from .config import options
from .recording import LiveRecorder
from .sequence import frame_files, read_frames
from .session import LiveTracker
from .tracked import LATENCY_COLUMNS, TrackLog

LATENCY = "latency.csv"


def _stats(values: list[float]) -> dict:
    v = np.asarray(values, dtype=np.float64)
    return {"mean": float(v.mean()), "p50": float(np.median(v)), "p95": float(np.percentile(v, 95)), "max": float(v.max())}


def track_folder(folder: str | Path, targets: GraspGroup, cfg: DictConfig, run_dir: RunDir) -> dict:
    """Track ``targets`` (grasps in the first frame's camera frame, with track ids; e.g.
    :func:`tracking_zoo.live.sequence.read_targets`) through the clouds of ``folder`` with
    ``cfg.detector`` and ``cfg.tracker``; writes the run folder (module docstring) and returns its summary."""
    opts = options(cfg)
    files = frame_files(folder)
    run_dir.write_config(cfg)
    run_dir.write_plugins()
    seed_everything(opts.seed)
    live = LiveTracker(build("detector", cfg.detector), build("tracker", cfg.tracker),
                       max_extent=opts.max_extent, drop_nonfinite=opts.drop_nonfinite)
    log = TrackLog(targets)
    rec = LiveRecorder(run_dir.recording_path, opts.record_points, opts.seed)
    try:
        for path, frame in track(read_frames(folder, opts.max_extent, opts.drop_nonfinite),
                                 f"{cfg.tracker.name} on {Path(folder).name}", total=len(files)):
            step = live.start(frame, targets) if frame.index == 0 else live.step(frame)
            log.add(path.name, step)
            rec.cloud(frame)
            rec.tracked(step.grasps, targets=frame.index == 0)
            rec.scalars({"detector_ms": step.detector_ms, "tracker_ms": step.tracker_ms, "latency_ms": step.latency_ms})
    finally:
        rec.close()
    log.write(run_dir.path)
    rows = log.latency_rows()
    run_dir.write_csv(LATENCY, rows, LATENCY_COLUMNS)
    later = rows[1:] or rows  # frame 0 is the reset, not a tracking step
    tracked = sum(r["tracked"] for r in rows[1:])
    summary = {
        "experiment": str(cfg.experiment), "folder": str(Path(folder).resolve()), "frames": len(rows),
        "targets": len(targets), "target_rows": targets.track_ids.tolist(),
        "detector": {"name": str(cfg.detector.name), "num_grasps": int(cfg.detector.num_grasps)},
        "tracker": {"name": str(cfg.tracker.name)},
        "tracked_share": tracked / (len(targets) * (len(rows) - 1)) if len(rows) > 1 else None,
        "detector_ms": _stats([r["detector_ms"] for r in later]),
        "tracker_ms": _stats([r["tracker_ms"] for r in later]),
        "latency_ms": _stats([r["latency_ms"] for r in later]),
    }
    run_dir.log(f"{len(rows)} frames, {len(targets)} targets, latency {summary['latency_ms']['mean']:.1f} ms/frame (mean after frame 0)")
    run_dir.write_summary(summary)
    return summary
