"""``tz bench [key=value ...]``: ms per stage and frames per second of the detect + track loop.

With ``--soak N`` it instead runs N frames through each detector + tracker pair on a
looping sequence and samples memory and time per frame (:mod:`tracking_zoo.eval.soak`).
"""

from __future__ import annotations

import argparse

NAME = "bench"
DEFAULT_CONFIG = "configs/experiment/quickstart.yaml"


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``tz bench`` to the ``tz`` sub-parsers; returns its parser."""
    sp = sub.add_parser(
        NAME, help="ms per stage and frames per second of the detect + track loop",
        description="Time the loop stage by stage (data, detect, track, evaluate; medians over the first frames of "
                    "the experiment's split) for every registered detector and tracker, or only those named by "
                    "detector.name= / tracker.name=, at each M and thread count. nearest runs in every bench as "
                    "the baseline; each row gives its loop rate and track time as ratios to nearest's in the same "
                    "run. --clouds full adds full-resolution camera clouds; with CUDA present every plugin with a "
                    "device option is measured on it too. With --soak N: N frames per detector + tracker pair on a looping sequence, sampling RSS "
                    "and time per frame every --every frames. See docs/reliability.md.",
    )
    sp.add_argument("overrides", nargs="*", help="experiment keys, key=value (detector.name=..., tracker.name=...)")
    sp.add_argument("--config", default=DEFAULT_CONFIG, help=f"experiment to take the dataset and plugins from ({DEFAULT_CONFIG})")
    sp.add_argument("--split", default=None, help="split to read frames from (default: the experiment's first)")
    sp.add_argument("--frames", type=int, default=12, help="frames per measurement (default 12)")
    sp.add_argument("--ms", type=int, nargs="+", default=[512, 1024, 2048], help="values of M (default 512 1024 2048)")
    sp.add_argument("--threads", type=int, nargs="+", default=[1, 2], help="thread counts (default 1 2)")
    sp.add_argument("--clouds", nargs="+", default=["benchmark"], choices=["benchmark", "full"],
                    help="benchmark: the experiment's frames (default); full: the same scenes as full-resolution "
                         "640 x 480 camera clouds (about 300 k points)")
    sp.add_argument("--json", default=None, help="also write the rows (or soak samples) to this JSON file")
    sp.add_argument("--soak", type=int, default=0, metavar="N", help="soak: N frames per detector + tracker pair")
    sp.add_argument("--every", type=int, default=500, help="soak: sample RSS and time per frame every this many frames")
    return sp


def run(args: argparse.Namespace) -> int:
    """Run ``tz bench``; returns the exit status."""
    import json

    from ..atomic import atomic_write_text
    from ..errors import ConfigError
    from ..paths import resolve_path
    from ..progress import status

    for name in ("frames", "every"):
        if getattr(args, name) < 2:
            raise ConfigError(f"tz bench: --{name} must be at least 2, got {getattr(args, name)}")
    if min(args.ms) < 1 or min(args.threads) < 1:
        raise ConfigError("tz bench: --ms and --threads take positive integers")
    from pathlib import Path

    here = resolve_path(args.config, base=Path.cwd())
    config = str(here if here.is_file() else resolve_path(args.config))  # else from the checkout
    if args.soak:
        from ..eval.soak import run_soak, soak_table

        results = run_soak(config, list(args.overrides), args.soak, args.every, split=args.split, log=status)
        print(soak_table(results))
        doc = [r.as_dict() for r in results]
    else:
        from ..eval.bench import as_dicts, run_bench, table

        rows = run_bench(config, list(args.overrides), args.ms, args.threads, args.frames, args.split, log=status,
                         clouds=tuple(args.clouds))
        print(table(rows))
        doc = as_dicts(rows)
    if args.json:
        atomic_write_text(resolve_path(args.json), json.dumps(doc, indent=1) + "\n")
    return 0
