"""``tz plot SWEEP_FOLDER``: matplotlib figures (PNG, SVG) of a sweep beside its table; prints the
sweep folder."""

from __future__ import annotations

import argparse

NAME = "plot"


def add_parser(sub) -> argparse.ArgumentParser:
    """Add ``tz plot`` to the ``tz`` sub-parsers; returns its parser."""
    sp = sub.add_parser(
        NAME, help="figures of a sweep (PNG, SVG) beside its table; prints the sweep folder",
        description="Draw a sweep folder's table.csv. A stress sweep (its splits differ in one moving_synth stress "
                    "setting: speed_scale, fps or occlusion_frames) gives mgta.png/.svg (MGTA with its 95 %% interval "
                    "against the axis, one line per variant), errors.png/.svg and breakpoints.csv (where each "
                    "variant's MGTA falls below half its base value); any other sweep gives mgta.png/.svg (bars with "
                    "intervals per split) and, when the summaries carry both protocols, protocols.png/.svg. "
                    "See docs/stress.md.",
    )
    sp.add_argument("folder", help="a sweep folder (the last line tz sweep prints)")
    return sp


def run(args: argparse.Namespace) -> int:
    """Run ``tz plot``; returns the exit status."""
    from pathlib import Path

    from ..errors import DataError
    from ..eval.plots import plot_sweep
    from ..progress import status

    folder = Path(args.folder)
    if not folder.is_dir():
        raise DataError(f"tz plot {folder}: no such folder")
    paths, points = plot_sweep(folder)
    for p in paths:
        status(f"wrote {p}")
    if points:  # a stress sweep: its break points as a Markdown table on stdout, the folder last
        print(f"| tracker | base MGTA | below half of it at {points[0]['axis']} |")
        print("|---|---|---|")
    for b in points:
        at = b["below_half_at"]
        print(f"| {b['variant']} | {b['base_mgta']:.2f} | " + (f"{at:g}" if at != "" else "not in the swept range") + " |")
    print(folder)
    return 0
