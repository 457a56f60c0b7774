"""``tz detect``'s work: one cloud file through a detector into a run folder.

The folder (``runs/<experiment>/<stamp>/``) holds ``grasps.npy`` (graspnet layout, best first,
as graspnetAPI's ``GraspGroup.save_npy`` writes it), ``grasps.png`` (the best grasps over the
cloud), ``recording.rrd``, ``config.yaml``, ``plugins.json``, ``log.txt`` and, last,
``summary.json``.
"""

from __future__ import annotations

from omegaconf import DictConfig

from ..atomic import atomic_path
from ..config import build
from ..detector_output import before_floor
from ..experiment import seed_everything
from ..runs import RunDir
from .clouds import Cloud, to_frame
from .config import options
from .picture import draw_grasps
from .recording import LiveRecorder
from ..timing import timed

GRASPS = "grasps.npy"
PICTURE = "grasps.png"


def camera_source(cloud) -> str:
    """Where a cloud's camera pose comes from: ``file``, or ``estimated`` (:mod:`tracking_zoo.live.camera`)."""
    return "file" if cloud.camera_pose is not None else "estimated"


def detect_cloud(cloud: Cloud, cfg: DictConfig, run_dir: RunDir) -> dict:
    """Detect grasps in ``cloud`` (:func:`tracking_zoo.live.clouds.read_cloud`) with ``cfg.detector``;
    writes the run folder (module docstring) and returns its summary."""
    opts = options(cfg)
    name = cloud.path.name if cloud.path is not None else "cloud"
    run_dir.write_config(cfg)
    run_dir.write_plugins()
    seed_everything(opts.seed)
    frame = to_frame(cloud)
    run_dir.log(f"cloud {cloud.path}: {len(cloud.points)} points, camera pose from {camera_source(cloud)}")
    detector = build("detector", cfg.detector)
    dets, ms = timed(detector.detect, frame)
    grasps = dets.grasps
    made = before_floor(detector)
    min_score = float(cfg.detector.min_score)
    run_dir.log(f"detector {cfg.detector.name}: {made} grasps in {ms:.1f} ms, {len(grasps)} kept at "
                f"detector.min_score = {min_score:g}; intrinsics: {cloud.intrinsics_source}")
    with atomic_path(run_dir.path / GRASPS, suffix=".npy") as tmp:
        grasps.save_npy(tmp)
    best = grasps[: opts.picture_grasps]
    draw_grasps(run_dir.path / PICTURE, frame, best, f"{name}: best {len(best)} of {len(grasps)} grasps "
                f"({cfg.detector.name}; yellow = best score)", opts.seed, whole_image=cloud.intrinsics_source != "none")
    rec = LiveRecorder(run_dir.recording_path, opts.record_points, opts.seed)
    try:
        rec.cloud(frame)
        rec.detections(best)
    finally:
        rec.close()
    summary = {
        "experiment": str(cfg.experiment), "cloud": str(cloud.path.resolve()) if cloud.path is not None else None, "points": len(cloud.points),
        "camera_pose": camera_source(cloud), "intrinsics": cloud.intrinsics_source,
        "detector": {"name": str(cfg.detector.name), "num_grasps": int(cfg.detector.num_grasps), "min_score": min_score},
        "detected": made, "grasps": len(grasps), "best_score": float(grasps.scores[0]) if len(grasps) else None, "detector_ms": ms,
    }
    run_dir.write_summary(summary)
    return summary
