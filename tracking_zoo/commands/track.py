"""``tz track FOLDER --targets GRASPS.npy[:ROWS] [key=value ...]``: a tracker over a user's recorded
clouds; prints the output folder."""

from __future__ import annotations

import argparse

NAME = "track"


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``tz track`` to the ``tz`` sub-parsers; returns its parser."""
    sp = sub.add_parser(
        NAME, usage="tz track FOLDER --targets GRASPS.npy[:ROWS] [key=value ...] [--skip-bad-frames]",
        help="a tracker over a folder of recorded clouds (tracked.npz, recording, latency); prints the output folder",
        description="Track target grasps through a recorded sequence: one cloud file per frame in FOLDER (name order; "
                    "optional timestamps.txt and camera_poses.npy), with any registered tracker (tracker.name=..., "
                    "default gnn) and detector (detector.name=..., default antipodal). Every cloud file is checked "
                    "before the first frame. Writes tracked.npz, latency.csv and recording.rrd into "
                    "runs/<experiment>/<stamp>/. Formats and options: docs/live.md.",
    )
    sp.add_argument("folder", help="folder of cloud files, one per frame")
    # nargs="+": overrides written after --targets come with it (argparse takes no positionals after an option)
    sp.add_argument("--targets", required=True, nargs="+", metavar=("GRASPS.npy[:ROWS]", "key=value"),
                    help="one grasp file, in the first frame's camera frame (e.g. a tz detect grasps.npy); ROWS like "
                         "0,3,5 or 0:4 or 2: (default: every row); each target's track id is its row. Overrides may "
                         "follow it")
    sp.add_argument("overrides", nargs="*", metavar="key=value",
                    help="tracker.name=..., detector.name=..., their options, max_extent=10, record_points=20000, ...")
    sp.add_argument("--skip-bad-frames", action="store_true",
                    help="skip (and record in log.txt and tracked.npz) a cloud file that cannot be read instead of "
                         "stopping there; the first file cannot be skipped")
    return sp


def run(args: argparse.Namespace) -> int:
    """Run ``tz track``; returns the exit status."""
    from .. import progress
    from ..errors import ConfigError
    from ..live.config import compose_live
    from ..live.sequence import read_targets
    from ..live.track import StoppedRun, check_bad_frames, track_folder
    from ..runs import RunDir

    targets, *after = args.targets
    extra = [a for a in after if "=" not in a]
    if extra:
        raise ConfigError(f"--targets takes one grasp file; '{extra[0]}' is not a key=value override "
                          f"(join several files into one grasps.npy first)")
    cfg = compose_live(list(args.overrides) + after, kinds=("detector", "tracker"), experiment=NAME)
    grasps = read_targets(targets)  # bad input fails before a folder is made
    bad = check_bad_frames(args.folder, cfg, args.skip_bad_frames)
    for b in bad:
        progress.status(f"skipping {b.reason}")
    run_dir = RunDir.create(str(cfg.experiment))
    progress.status(f"output folder: {run_dir.path}")
    try:
        summary = track_folder(args.folder, grasps, cfg, run_dir, args.skip_bad_frames)
    except StoppedRun:
        print(run_dir.path)  # the partial folder is still the main result
        raise
    skipped = f", {len(summary['skipped'])} skipped" if summary["skipped"] else ""
    progress.status(f"{summary['frames']} frames{skipped}, latency {summary['latency_ms']['mean']:.0f} ms/frame (mean)")
    print(run_dir.path)
    return 0
