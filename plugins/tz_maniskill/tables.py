"""Markdown tables of an executor sweep: success per scene kind, failure reasons, the
multi-object failures by where the tracked grasp was when the fingers closed, wall time.

    python -m tz_maniskill.tables FOLDER [FOLDER ...]

Reads the executor ``summary.json`` files (``by_kind``, ``reasons``, ``wall_s_per_episode``) of
sweep folders (one per variant) and run folders (``tz run``), and the ``episodes.csv`` beside each
(``kind``, ``success``, ``object_switches``, ``on_target_at_close``), and prints four tables with
one row per variant or tracker; runs of the same name (e.g. the same sweep run with other seeds)
are pooled into one row.
"""

from __future__ import annotations

import csv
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
            s = json.loads(f.read_text()) | {"multi_failures": multi_failures(f.parent / "episodes.csv")}
            out[label] = pool(out[label], s) if label in out else s
    return dict(sorted(out.items()))


#: The multi-object failures counted by :func:`multi_failures`, as the table's columns name them.
MULTI_FAILURES = {"on_target": "closed with the tracked grasp on the target",
                  "off_target": "closed with it on another object", "no_close": "never closed",
                  "switched": "with an object switch"}


def multi_failures(episodes_csv: Path) -> dict[str, int] | None:
    """Counts of the failed multi-object episodes of one run's ``episodes.csv``: the fingers closed
    with the tracked grasp on the target object, on another, or never closed, and those in which
    the tracker's output switched objects; None where the run has no ``episodes.csv``."""
    if not episodes_csv.is_file():
        return None
    counts = dict.fromkeys(MULTI_FAILURES, 0)
    with episodes_csv.open(newline="") as f:
        for row in csv.DictReader(f):
            if row["kind"] != "multi" or row["success"] == "True":
                continue
            closed = row["on_target_at_close"]
            counts["on_target" if closed == "True" else "off_target" if closed == "False" else "no_close"] += 1
            counts["switched"] += float(row["object_switches"] or 0) > 0
    return counts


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
    ma, mb = a.get("multi_failures"), b.get("multi_failures")
    multi = None if ma is None or mb is None else {k: ma[k] + mb[k] for k in MULTI_FAILURES}
    return {"episodes": ea + eb, "successes": a["successes"] + b["successes"], "by_kind": by_kind,
            "reasons": reasons, "wall_s_per_episode": wall, "multi_failures": multi}


def _kind(s: dict, kind: str) -> str:
    k = s.get("by_kind", {}).get(kind)
    return f"{k['successes']}/{k['episodes']} ({100 * k['success_rate']:.0f} %)" if k else "-"


def tables(summaries: dict[str, dict]) -> str:
    """The four markdown tables for ``summaries`` ({label: executor summary, with ``multi_failures``})."""
    lines = ["| variant | single-object | multi-object | all |", "|---|---|---|---|"]
    for label, s in summaries.items():
        lines.append(f"| {label} | {_kind(s, 'single')} | {_kind(s, 'multi')} | {s['successes']}/{s['episodes']} |")
    reasons = sorted({r for s in summaries.values() for r in s.get("reasons", {}) if r != "success"}) or ["failures"]
    lines += ["", "| variant | " + " | ".join(reasons) + " |", "|---|" + "---|" * len(reasons)]
    for label, s in summaries.items():
        lines.append(f"| {label} | " + " | ".join(str(s.get("reasons", {}).get(r, 0)) for r in reasons) + " |")
    lines += ["", "| variant | multi-object failures | " + " | ".join(MULTI_FAILURES.values()) + " |",
              "|---|---|" + "---|" * len(MULTI_FAILURES)]
    for label, s in summaries.items():
        m = s.get("multi_failures")
        cells = [str(m[k]) for k in MULTI_FAILURES] if m else ["-"] * len(MULTI_FAILURES)
        n = sum(m[k] for k in ("on_target", "off_target", "no_close")) if m else "-"
        lines.append(f"| {label} | {n} | " + " | ".join(cells) + " |")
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
    try:
        print(tables(load([Path(a) for a in args])))
    except DataError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
