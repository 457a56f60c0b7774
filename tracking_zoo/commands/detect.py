"""``tz detect CLOUD [key=value ...]``: grasps for a user's point cloud file; prints the output folder."""

from __future__ import annotations

import argparse

NAME = "detect"


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``tz detect`` to the ``tz`` sub-parsers; returns its parser."""
    sp = sub.add_parser(
        NAME, help="grasps for a point cloud file (grasps.npy, picture, recording); prints the output folder",
        description="Detect grasps in one point cloud (.ply, .pcd, .npz, .npy; metres, OpenCV camera frame) with any "
                    "registered detector (detector.name=..., default antipodal). Writes grasps.npy (graspnetAPI layout), "
                    "grasps.png and recording.rrd into runs/<experiment>/<stamp>/. Formats and options: docs/live.md.",
    )
    sp.add_argument("cloud", help="point cloud file: .ply, .pcd, .npz (xyz [, rgb, camera_pose, ...]) or .npy (N x 3 or N x 6)")
    sp.add_argument("overrides", nargs="*", metavar="key=value",
                    help="detector.name=..., detector.<option>=..., detector.min_score=..., max_extent=10, "
                         "drop_nonfinite=false, picture_grasps=50, ...")
    sp.add_argument("--intrinsics", metavar="fx,fy,cx,cy[,W,H]|FILE", default=None,
                    help="the camera's intrinsics in pixels (or a .npy / text file holding the 3 x 3 matrix) for "
                         "grasps.png; they replace the file's own or those estimated from an organised cloud")
    return sp


def run(args: argparse.Namespace) -> int:
    """Run ``tz detect``; returns the exit status."""
    from dataclasses import replace

    from .. import progress
    from ..live.clouds import image_size_of, parse_intrinsics, read_cloud
    from ..live.config import compose_live, options
    from ..live.detect import detect_cloud
    from ..runs import RunDir

    cfg = compose_live(args.overrides, kinds=("detector",), experiment=NAME)
    opts = options(cfg)
    cloud = read_cloud(args.cloud, opts.max_extent, opts.drop_nonfinite)  # a bad file fails before a folder is made
    if args.intrinsics is not None:
        K, size = parse_intrinsics(args.intrinsics)
        cloud = replace(cloud, intrinsics=K, image_size=size or cloud.image_size or image_size_of(K), intrinsics_source="option")
    run_dir = RunDir.create(str(cfg.experiment))
    progress.status(f"output folder: {run_dir.path}")
    summary = detect_cloud(cloud, cfg, run_dir)
    progress.status(f"{summary['detected']} grasps in {summary['detector_ms']:.0f} ms; kept {summary['grasps']} "
                    f"scoring at least detector.min_score = {summary['detector']['min_score']:g}")
    print(run_dir.path)
    return 0
