"""``tz track FOLDER --targets GRASPS.npy[:ROWS] [key=value ...]``: a tracker over a user's recorded
clouds; prints the output folder."""

from __future__ import annotations

import argparse

NAME = "track"


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``tz track`` to the ``tz`` sub-parsers; returns its parser."""
    sp = sub.add_parser(
        NAME, usage="tz track FOLDER --targets GRASPS.npy[:ROWS] [key=value ...]", help="a tracker over a folder of recorded clouds (tracked.npz, recording, latency); prints the output folder",
        description="Track target grasps through a recorded sequence: one cloud file per frame in FOLDER (name order; "
                    "optional timestamps.txt and camera_poses.npy), with any registered tracker (tracker.name=..., "
                    "default gnn) and detector (detector.name=..., default antipodal). Writes tracked.npz, latency.csv "
                    "and recording.rrd into runs/<experiment>/<stamp>/. Formats and options: docs/live.md.",
    )
    sp.add_argument("folder", help="folder of cloud files, one per frame")
    # nargs="+": overrides written after --targets come with it (argparse takes no positionals after an option)
    sp.add_argument("--targets", required=True, nargs="+", metavar="GRASPS.npy[:ROWS]",
                    help="grasps in the first frame's camera frame (e.g. a tz detect grasps.npy); ROWS like 0,3,5 or 0:4 "
                         "(default: every row); each target's track id is its row")
    sp.add_argument("overrides", nargs="*", metavar="key=value",
                    help="tracker.name=..., detector.name=..., their options, max_extent=10, record_points=20000, ...")
    return sp


def run(args: argparse.Namespace) -> int:
    """Run ``tz track``; returns the exit status."""
    from .. import progress
    from ..live.config import compose_live
    from ..live.sequence import frame_files, read_targets
    from ..live.track import track_folder
    from ..runs import RunDir

    targets, *after = args.targets
    cfg = compose_live(list(args.overrides) + after, kinds=("detector", "tracker"), experiment=NAME)
    grasps = read_targets(targets)  # bad input fails before a folder is made
    frame_files(args.folder)
    run_dir = RunDir.create(str(cfg.experiment))
    progress.status(f"output folder: {run_dir.path}")
    summary = track_folder(args.folder, grasps, cfg, run_dir)
    progress.status(f"{summary['frames']} frames, latency {summary['latency_ms']['mean']:.0f} ms/frame (mean)")
    print(run_dir.path)
    return 0
