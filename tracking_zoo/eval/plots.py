"""Figures of a sweep folder (``tz plot``), drawn with matplotlib from its ``table.csv``.

* A stress sweep (its splits differ in one stress setting of ``moving_synth``:
  ``speed_scale``, ``fps`` or ``occlusion_frames``, read from the variants'
  ``config.yaml``): ``mgta.{png,svg}``, MGTA with its 95 % interval against the
  axis, one line per variant (tracker); ``errors.{png,svg}``, the translation and
  rotation errors the same way; ``breakpoints.csv``, where each variant's MGTA
  first falls below half its value at the base setting.
* Any other sweep: ``mgta.{png,svg}``, bars with 95 % intervals per split and
  variant; when the variants' summaries carry the published protocol,
  ``protocols.{png,svg}``, both protocols' MGTA side by side.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

from ..atomic import atomic_path
from ..errors import DataError

#: stress settings of a moving_synth split: (label, default, value -> plotted x)
STRESS_AXES = {
    "speed_scale": ("object speed scale (x the benchmark's)", 1.0, lambda v, fps: float(v)),
    "fps": ("time between frames (ms)", 0.0, lambda v, fps: 1000.0 / float(v or fps)),
    "occlusion_frames": ("occlusion gap (frames out of view)", 0, lambda v, fps: float(v)),
}
FORMATS = ("png", "svg")


@dataclass
class StressAxis:
    """The axis of a stress sweep: its setting, label, x per split and the base split."""

    key: str
    label: str
    x: dict[str, float]
    base: str


def read_table(folder: Path) -> list[dict]:
    """Rows of ``folder/table.csv`` with the numeric columns as floats (NaN when empty)."""
    path = Path(folder) / "table.csv"
    if not path.is_file():
        raise DataError(f"{folder}: no table.csv; is it a sweep folder (tz sweep prints one)?")
    rows = []
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            rows.append({k: (v if k in ("variant", "split", "status") else _num(v)) for k, v in row.items()})
    if not rows or "split" not in rows[0]:
        raise DataError(f"{path}: no tracking rows (variant, split, mgta, ...) to plot")
    return rows


def _num(v: str | None) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _variant_config(folder: Path, variant: str) -> dict | None:
    """The variant's resolved config: its run folder's ``config.yaml``, else the first one below it
    (a sweep that runs a variant in parts keeps one per part, each with every split's settings)."""
    root = Path(folder) / variant
    paths = [root / "config.yaml"] if (root / "config.yaml").is_file() else sorted(root.glob("**/config.yaml"))
    if not paths:
        return None
    import yaml

    return yaml.safe_load(paths[0].read_text())


def stress_axis(folder: Path, rows: list[dict]) -> StressAxis | None:
    """The sweep's stress axis, or None when its splits do not differ in exactly one stress setting."""
    splits = list(dict.fromkeys(r["split"] for r in rows))
    cfg = next((c for v in dict.fromkeys(r["variant"] for r in rows) if (c := _variant_config(folder, v))), None)
    if cfg is None or len(splits) < 2:
        return None
    ds = cfg.get("dataset") or {}
    settings = ds.get("splits") or {}
    if not all(s in settings for s in splits):
        return None
    varying = [k for k, (_, default, _) in STRESS_AXES.items()
               if len({settings[s].get(k, default) for s in splits}) > 1]
    if len(varying) != 1:
        return None
    key = varying[0]
    label, default, to_x = STRESS_AXES[key]
    fps = float(ds.get("fps", 10.0))
    x = {s: to_x(settings[s].get(key, default), fps) for s in splits}
    base_x = to_x(default, fps)
    base = next((s for s in splits if math.isclose(x[s], base_x)), min(splits, key=lambda s: x[s]))
    return StressAxis(key, label, x, base)


def breakpoints(rows: list[dict], axis: StressAxis) -> list[dict]:
    """Per variant: its base MGTA and the first axis value (in increasing x) where MGTA < base / 2
    (empty when it never falls that low in the swept range)."""
    out = []
    for variant in dict.fromkeys(r["variant"] for r in rows):
        pts = sorted((axis.x[r["split"]], r["mgta"]) for r in rows if r["variant"] == variant)
        base = next((r["mgta"] for r in rows if r["variant"] == variant and r["split"] == axis.base), math.nan)
        below = [x for x, m in pts if x > axis.x[axis.base] and m < base / 2]
        out.append({"variant": variant, "axis": axis.label, "base_mgta": base,
                    "below_half_at": below[0] if below and math.isfinite(base) else ""})
    return out


def _save(fig, folder: Path, stem: str) -> list[Path]:
    paths = []
    for fmt in FORMATS:
        path = Path(folder) / f"{stem}.{fmt}"
        with atomic_path(path, suffix=f".{fmt}") as tmp:
            fig.savefig(tmp, format=fmt, dpi=120, bbox_inches="tight")
        paths.append(path)
    return paths


def _lines(ax, rows: list[dict], axis: StressAxis, column: str, with_ci: bool) -> None:
    for variant in dict.fromkeys(r["variant"] for r in rows):
        pts = sorted((axis.x[r["split"]], r) for r in rows if r["variant"] == variant)
        xs = [x for x, _ in pts]
        ys = [r[column] for _, r in pts]
        (line,) = ax.plot(xs, ys, marker="o", label=variant)
        if with_ci:
            ax.fill_between(xs, [r["mgta_ci95_lo"] for _, r in pts], [r["mgta_ci95_hi"] for _, r in pts],
                            color=line.get_color(), alpha=0.2, linewidth=0)
    ax.set_xlabel(axis.label)
    ax.grid(alpha=0.3)


def plot_stress(folder: Path, rows: list[dict], axis: StressAxis, title: str = "") -> list[Path]:
    """``mgta`` and ``errors`` figures (PNG, SVG) of a stress sweep; returns their paths."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    _lines(ax, rows, axis, "mgta", with_ci=True)
    ax.set_ylabel("MGTA (95 % interval)")
    ax.set_title(title)
    ax.legend()
    paths = _save(fig, folder, "mgta")
    plt.close(fig)
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for a, (col, label) in zip(axes, (("trans_err_cm", "translation error (cm)"), ("rot_err_deg", "rotation error (deg)"))):
        _lines(a, rows, axis, col, with_ci=False)
        a.set_ylabel(label)
    axes[0].legend()
    fig.suptitle(title)
    paths += _save(fig, folder, "errors")
    plt.close(fig)
    return paths


def _bars(ax, splits: list[str], series: dict[str, list[tuple[float, float, float]]]) -> None:
    """Grouped bars: per split, one bar per series name with (value, lo, hi)."""
    width = 0.8 / max(len(series), 1)
    for i, (name, vals) in enumerate(series.items()):
        xs = [j + (i - (len(series) - 1) / 2) * width for j in range(len(splits))]
        ys = [v for v, _, _ in vals]
        err = [[max(v - lo, 0) if math.isfinite(lo) else 0 for v, lo, _ in vals],
               [max(hi - v, 0) if math.isfinite(hi) else 0 for v, _, hi in vals]]
        ax.bar(xs, ys, width, yerr=err, capsize=3, label=name)
    ax.set_xticks(range(len(splits)), splits)
    ax.axhline(0.0, color="black", linewidth=0.6)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize="small")


def plot_bars(folder: Path, rows: list[dict], title: str = "") -> list[Path]:
    """``mgta`` bars per split and variant (and ``protocols`` when the summaries carry the
    published figures); returns the paths written."""
    import matplotlib.pyplot as plt

    splits = list(dict.fromkeys(r["split"] for r in rows))
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    at = {(r["variant"], r["split"]): r for r in rows}
    nan3 = (math.nan, math.nan, math.nan)
    series = {v: [(at[v, s]["mgta"], at[v, s]["mgta_ci95_lo"], at[v, s]["mgta_ci95_hi"]) if (v, s) in at else nan3
                  for s in splits] for v in variants}
    fig, ax = plt.subplots(figsize=(max(5.0, 1.2 * len(splits) * max(len(variants), 1) * 0.6), 3.8))
    _bars(ax, splits, series)
    ax.set_ylabel("MGTA (95 % interval)")
    ax.set_title(title)
    paths = _save(fig, folder, "mgta")
    plt.close(fig)

    both = protocol_pairs(folder, variants, splits)
    if both:
        fig, axes = plt.subplots(1, len(splits), figsize=(max(5.0, 2.2 * len(variants)) * len(splits), 3.8), squeeze=False)
        for a, split in zip(axes[0], splits):
            _bars(a, variants, {p: [both[v][split][p] if split in both[v] else nan3 for v in variants]
                                for p in ("strict", "published")})
            a.set_title(f"{title} {split}".strip())
            a.set_ylabel("MGTA (95 % interval)")
        paths += _save(fig, folder, "protocols")
        plt.close(fig)
    return paths


def protocol_pairs(folder: Path, variants: list[str], splits: list[str]) -> dict:
    """{variant: {split: {"strict": (mgta, lo, hi), "published": (...)}}} from the variants'
    summaries, or {} when any lacks the published figures."""
    out: dict = {}
    for v in variants:
        path = Path(folder) / v / "summary.json"
        if not path.is_file():
            return {}
        s = json.loads(path.read_text()).get("splits") or {}
        out[v] = {}
        for split in splits:
            m = s.get(split)
            if not m or m.get("mgta_published") is None:
                return {}
            pub = m.get("mgta_published_ci95") or [math.nan, math.nan]
            strict_key = "mgta_strict" if m.get("protocol") == "published" else "mgta"
            strict_ci = m.get(f"{strict_key}_ci95") or [math.nan, math.nan]
            out[v][split] = {"strict": (m[strict_key], *_floats(strict_ci)), "published": (m["mgta_published"], *_floats(pub))}
    return out


def _floats(pair) -> tuple[float, float]:
    return tuple(math.nan if x is None else float(x) for x in pair)  # type: ignore[return-value]


def plot_sweep(folder: str | Path) -> tuple[list[Path], list[dict]]:
    """Draw a sweep folder's figures beside its table; returns (paths written, stress break points
    or [] for a sweep that is not a stress sweep)."""
    import matplotlib

    matplotlib.use("Agg")
    folder = Path(folder)
    rows = [r for r in read_table(folder) if math.isfinite(r.get("mgta", math.nan))]
    if not rows:
        raise DataError(f"{folder}/table.csv: no row with an MGTA to plot")
    title = folder.parent.name if folder.parent.name not in ("", ".") else folder.name
    axis = stress_axis(folder, rows)
    if axis is None:
        return plot_bars(folder, rows, title), []
    paths = plot_stress(folder, rows, axis, title)
    points = breakpoints(rows, axis)
    path = folder / "breakpoints.csv"
    with atomic_path(path, suffix=".csv") as tmp, open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=["variant", "axis", "base_mgta", "below_half_at"], lineterminator="\n")
        w.writeheader()
        w.writerows(points)
    return paths + [path], points
