"""Markdown tables of an executor sweep: success per scene kind, failure reasons, wall time.

    python -m tz_maniskill.tables SWEEP_FOLDER [SWEEP_FOLDER ...]

Reads each variant's ``summary.json`` (``by_kind``, ``reasons``, ``wall_s_per_episode``) under
the sweep folders (a variant folder holds ``summary.json``) and prints three tables, one row per
variant (prefixed by the folder's name when several folders are given).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from tracking_zoo.errors import DataError


def load(folders: list[Path]) -> dict[str, dict]:
    """{row label: summary} of every variant under ``folders`` (sorted by variant name)."""
    out: dict[str, dict] = {}
    for folder in folders:
        files = sorted(Path(folder).glob("*/summary.json"))
        if not files:
            raise DataError(f"{folder}: no <variant>/summary.json (not a sweep folder?)")
        for f in files:
            label = f.parent.name if len(folders) == 1 else f"{Path(folder).name}/{f.parent.name}"
            out[label] = json.loads(f.read_text())
    return out


def _kind(s: dict, kind: str) -> str:
    k = s.get("by_kind", {}).get(kind)
    return f"{k['successes']}/{k['episodes']} ({100 * k['success_rate']:.0f} %)" if k else "-"


def tables(summaries: dict[str, dict]) -> str:
    """The three markdown tables for ``summaries`` ({label: executor summary})."""
    lines = ["| variant | single-object | multi-object | all |", "|---|---|---|---|"]
    for label, s in summaries.items():
        lines.append(f"| {label} | {_kind(s, 'single')} | {_kind(s, 'multi')} | {s['successes']}/{s['episodes']} |")
    reasons = sorted({r for s in summaries.values() for r in s.get("reasons", {}) if r != "success"})
    lines += ["", "| variant | " + " | ".join(reasons) + " |", "|---|" + "---|" * len(reasons)]
    for label, s in summaries.items():
        lines.append(f"| {label} | " + " | ".join(str(s.get("reasons", {}).get(r, 0)) for r in reasons) + " |")
    lines += ["", "| variant | wall s / episode, mean | max |", "|---|---|---|"]
    for label, s in summaries.items():
        w = s.get("wall_s_per_episode", {})
        lines.append(f"| {label} | {w.get('mean', 0.0):.1f} | {w.get('max', 0.0):.1f} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Print the tables of the sweep folders in ``argv``."""
    args = sys.argv[1:] if argv is None else argv
    if not args:
        print(__doc__)
        return 2
    print(tables(load([Path(a) for a in args])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
