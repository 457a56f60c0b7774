"""``report.html`` of a comparison: the table and matplotlib figures (PNG files beside it
under ``figures/``, referenced by relative paths), one static page that opens from disk
with no server and no script.

Figures: ``metrics.png`` (a panel per metric: MGTA with its 95% bootstrap interval,
translation and rotation error, coverage, tracker ms per frame; a bar per run and
split) and ``per_sequence.png`` (each sequence's MGTA per run and split, from the
runs' ``per_sequence.csv``).
"""

from __future__ import annotations

import csv
import html
import math
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..atomic import atomic_path, atomic_write_text
from .table import cell, metric_columns

#: (column, panel title) of the metrics figure
PANELS = (("mgta", "MGTA ↑ (95% CI)"), ("trans_err_cm", "translation error (cm) ↓"),
          ("rot_err_deg", "rotation error (deg) ↓"), ("coverage", "coverage ↑"),
          ("tracker_ms_per_frame", "tracker ms per frame ↓"))


def _num(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _save(fig: Any, path: Path) -> Path:
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    return path


def metrics_figure(rows: list[dict], path: Path) -> Path | None:
    """Bars of each :data:`PANELS` metric per run (x) and split (colour); None without tracking rows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    rows = [r for r in rows if "mgta" in r]
    if not rows:
        return None
    runs = list(dict.fromkeys(r["run"] for r in rows))
    splits = list(dict.fromkeys(r["split"] for r in rows))
    width = 0.8 / max(1, len(splits))
    fig, axes = plt.subplots(1, len(PANELS), figsize=(3.2 * len(PANELS), 3.4), squeeze=False)
    for ax, (col, title) in zip(axes[0], PANELS):
        for k, split in enumerate(splits):
            vals, lo, hi = [], [], []
            for run in runs:
                r = next((r for r in rows if r["run"] == run and r["split"] == split), {})
                v = _num(r.get(col))
                vals.append(v)
                lo.append(v - _num(r.get("mgta_ci95_lo")) if col == "mgta" else 0.0)
                hi.append(_num(r.get("mgta_ci95_hi")) - v if col == "mgta" else 0.0)
            x = np.arange(len(runs)) + (k - (len(splits) - 1) / 2) * width
            err = np.nan_to_num(np.array([lo, hi])) if col == "mgta" else None
            ax.bar(x, np.nan_to_num(vals), width, yerr=err, capsize=3, label=split or "-")
        ax.set_title(title, fontsize=9)
        ax.set_xticks(np.arange(len(runs)), runs, rotation=30, ha="right", fontsize=7)
        ax.tick_params(axis="y", labelsize=7)
        ax.grid(axis="y", alpha=0.3)
    if len(splits) > 1:
        handles, names = axes[0][0].get_legend_handles_labels()
        fig.legend(handles, names, loc="upper center", ncol=len(splits), fontsize=8, title="split", title_fontsize=8,
                   bbox_to_anchor=(0.5, 1.12))
    else:
        fig.suptitle(f"split {splits[0]}", fontsize=9, y=1.02)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
    return path


def per_sequence_figure(runs: Mapping[str, Path], path: Path) -> Path | None:
    """Each sequence's MGTA (a dot) per run and split; None when no run has a per_sequence.csv."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points: dict[tuple[str, str], list[float]] = {}
    for name, folder in runs.items():
        f = Path(folder) / "per_sequence.csv"
        if not f.is_file():
            continue
        with open(f, newline="", encoding="utf-8") as fh:
            for r in csv.DictReader(fh):
                points.setdefault((name, r.get("split", "")), []).append(_num(r.get("mgta")))
    if not points:
        return None
    keys = list(points)
    fig, ax = plt.subplots(figsize=(max(4.0, 0.9 * len(keys) + 1.5), 3.2))
    for i, key in enumerate(keys):
        ys = [y for y in points[key] if math.isfinite(y)]
        ax.scatter([i] * len(ys), ys, s=14, alpha=0.7)
        if ys:
            ax.hlines(sum(ys) / len(ys), i - 0.3, i + 0.3, colors="black", linewidth=1)
    ax.set_xticks(range(len(keys)), [f"{n}\n{s}" for n, s in keys], fontsize=7, rotation=30, ha="right")
    ax.set_ylabel("MGTA of a sequence", fontsize=8)
    ax.set_title("MGTA per sequence (line: mean of the sequences)", fontsize=9)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
    return path


def _table_html(rows: list[dict], cols: list[str]) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in cols)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(cell(r.get(c)))}</td>" for c in cols) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def split_columns(columns: list[str]) -> tuple[list[str], list[str]]:
    """(the differing config keys, the metric columns) of a comparison table's columns."""
    metrics = set(metric_columns())
    keys = [c for c in columns if c not in ("run", "split", "folder") and c not in metrics]
    return keys, [c for c in columns if c in metrics]


STYLE = """body{font-family:sans-serif;margin:2em;max-width:1400px;color:#222}
table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;padding:3px 6px;text-align:right}
th{background:#f0f0f0}td:first-child,td:nth-child(2){text-align:left}img{max-width:100%;border:1px solid #eee}
code{background:#f4f4f4;padding:0 3px}"""


def write_report(folder: Path, rows: list[dict], columns: list[str], summaries: Mapping[str, Any],
                 runs: Mapping[str, Path]) -> Path:
    """``report.html`` and its figures in ``folder``; returns the report's path."""
    figures = folder / "figures"
    made = [f for f in (metrics_figure(rows, figures / "metrics.png"), per_sequence_figure(runs, figures / "per_sequence.png"))
            if f is not None]
    inputs = "".join(f"<li><code>{html.escape(n)}</code>: {html.escape(str(p))}</li>" for n, p in runs.items())
    keys, metrics = split_columns(columns)
    by_run = list({r["run"]: r for r in rows}.values())
    config = (_table_html(by_run, ["run", *keys]) if keys else "<p>All runs have the same config.</p>")
    imgs = "".join(f'<figure><img src="figures/{f.name}" alt="{f.stem}"></figure>' for f in made)
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>tracking-zoo comparison</title><style>{STYLE}</style></head>
<body><h1>Comparison of {len(runs)} run(s)</h1>
<p>Written {time.strftime('%Y-%m-%d %H:%M:%S')}. MGTA with its 95% bootstrap interval over sequences; errors in cm
and deg to each target's own ground truth; coverage: the share of present target-frames with an output. The
recordings side by side: <code>rerun compare.rrd</code>; the same table with the config columns:
<code>table.csv</code>.</p>
{_table_html(rows, ["run", "split", *metrics])}
<h2>Figures</h2>{imgs}
<h2>Config keys that differ</h2>{config}
<h2>Runs</h2><ul>{inputs}</ul>
</body></html>
"""
    atomic_write_text(folder / "report.html", page)
    return folder / "report.html"
