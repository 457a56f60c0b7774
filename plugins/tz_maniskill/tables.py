"""Markdown tables of an executor sweep: success per scene kind, failure reasons, wall time.

    python -m tz_maniskill.tables FOLDER [FOLDER ...]

Reads the executor ``summary.json`` files (``by_kind``, ``reasons``, ``wall_s_per_episode``) of
sweep folders (one per variant) and run folders (``tz run``), and prints three tables with one
row per variant or tracker; runs of the same name (e.g. the same sweep run with other seeds) are
pooled into one row.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from tracking_zoo.errors import DataError


def load(folders: list[Path]) -> dict[str, dict]:
    """{row label: summary} of every variant / run under ``folders``, same labels pooled."""
    out: dict[str, dict] = {}
    for folder in folders:
        folder = Path(folder)
        if (folder / "summary.json").is_file():
            found = {json.loads((folder / "summary.json").read_text())["tracker"]["name"]: folder / "summary.json"}
        else:
            found = {f.parent.name: f for f in sorted(folder.glob("*/summary.json"))}
        if not found:
            raise DataError(f"{folder}: no summary.json and no <variant>/summary.json (not a run or sweep folder?)")
        for label, f in found.items():
            s = json.loads(f.read_text())
            out[label] = pool(out[label], s) if label in out else s
    return dict(sorted(out.items()))


def pool(a: dict, b: dict) -> dict:
    """Two executor summaries as one (counts added, wall time mean weighted by episodes, max of max)."""
    by_kind = {}
    for k in set(a.get("by_kind", {})) | set(b.get("by_kind", {})):
        e = sum(x.get("by_kind", {}).get(k, {}).get("episodes", 0) for x in (a, b))
        n = sum(x.get("by_kind", {}).get(k, {}).get("successes", 0) for x in (a, b))
        by_kind[k] = {"episodes": e, "successes": n, "success_rate": n / e if e else 0.0}
    reasons = {r: a.get("reasons", {}).get(r, 0) + b.get("reasons", {}).get(r, 0)
               for r in set(a.get("reasons", {})) | set(b.get("reasons", {}))}
    ea, eb = a["episodes"], b["episodes"]
    wa, wb = a.get("wall_s_per_episode", {}), b.get("wall_s_per_episode", {})
    wall = {"mean": (wa.get("mean", 0.0) * ea + wb.get("mean", 0.0) * eb) / max(ea + eb, 1),
            "max": max(wa.get("max", 0.0), wb.get("max", 0.0))}
    return {"episodes": ea + eb, "successes": a["successes"] + b["successes"], "by_kind": by_kind,
            "reasons": reasons, "wall_s_per_episode": wall}


def _kind(s: dict, kind: str) -> str:
    k = s.get("by_kind", {}).get(kind)
    return f"{k['successes']}/{k['episodes']} ({100 * k['success_rate']:.0f} %)" if k else "-"


def tables(summaries: dict[str, dict]) -> str:
    """The three markdown tables for ``summaries`` ({label: executor summary})."""
    lines = ["| variant | single-object | multi-object | all |", "|---|---|---|---|"]
    for label, s in summaries.items():
        lines.append(f"| {label} | {_kind(s, 'single')} | {_kind(s, 'multi')} | {s['successes']}/{s['episodes']} |")
    reasons = sorted({r for s in summaries.values() for r in s.get("reasons", {}) if r != "success"}) or ["failures"]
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
