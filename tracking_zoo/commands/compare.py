"""``tz compare RUN_OR_SWEEP ...``: one table, ``compare.rrd`` and ``report.html`` over any runs
and sweeps (:mod:`tracking_zoo.eval.comparison`); prints the comparison folder."""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "compare"


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``tz compare`` to the ``tz`` sub-parsers; returns its parser."""
    p = sub.add_parser(NAME, help="one table, compare.rrd and report.html over runs and sweeps; prints the comparison folder")
    p.add_argument("folders", nargs="+", type=Path, metavar="RUN_OR_SWEEP", help="run folders and sweep folders")
    p.add_argument("--out", type=Path, default=None, help="the comparison folder (default: a new runs/compare/<stamp>/)")
    return p


def run(args: argparse.Namespace) -> int:
    """Write the comparison; returns 0."""
    from ..eval.comparison import compare_runs

    print(compare_runs(list(args.folders), args.out))
    return 0
