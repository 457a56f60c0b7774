"""Comparison tables of a sweep: ``table.md`` (laid out like the paper's Table 1)
and ``table.csv`` (the columns of docs/definitions.md), from the variants' summaries.

Tracking summaries (with ``splits``) give one row per variant and split;
executor summaries (with ``success_rate``) one row per variant. Both kinds may
appear in one sweep; the CSV then has the union of the columns.

Columns beyond those appear only when needed: with several seeds,
``seeds`` and, for each of :data:`SEED_COLUMNS`, ``<metric>_seed_mean`` and
``<metric>_seed_std`` (mean and standard deviation over seeds, beside the
bootstrap interval over every sequence of every seed; executor rows: the first
seed's success rate, with ``success_rate_seed_mean`` / ``_std``); when a variant
failed (its summary is ``{"failed": reason, "planned_splits": [...]}``),
``status`` (``ok`` or ``failed: <reason>``) with empty metrics on its rows.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping
from typing import Any

TRACKING_COLUMNS = [
    "variant", "split", "mgta", "mgta_ci95_lo", "mgta_ci95_hi", "trans_err_cm", "rot_err_deg", "coverage",
    "detector_recall", "idsw", "object_switches", "switched_targets", "detector_ms_per_frame", "tracker_ms_per_frame",
]
EXECUTOR_COLUMNS = ["variant", "tracker", "detector", "episodes", "successes", "success_rate", "object_switches"]
#: metrics given as mean and std over seeds
SEED_COLUMNS = ("mgta", "trans_err_cm", "rot_err_deg", "coverage")
#: per-kind success rates, when an executor summary has ``by_kind`` (the paper's Tables 3 / 4)
EXECUTOR_KINDS = ("single", "multi")


def metric_columns() -> list[str]:
    """Every metric column a table may have, in order (tracking, then executor)."""
    return [c for c in dict.fromkeys(TRACKING_COLUMNS + EXECUTOR_COLUMNS) if c not in ("variant", "split")]


def cell(v: Any) -> str:
    """A comparison table's cell: floats with 3 decimals, None and empty as ``-``."""
    if v is None or v == "":
        return "-"
    if isinstance(v, float):
        return f"{v:.3f}"
    return str(v)


def _name(block: Any) -> str:
    return str(block.get("name", "")) if isinstance(block, Mapping) else str(block or "")


def is_tracking(summary: Mapping) -> bool:
    """Whether a summary is a tracking run's (it has per-split metrics)."""
    return isinstance(summary.get("splits"), Mapping)


def is_failed(summary: Mapping) -> bool:
    """Whether a table entry stands for a failed variant (``{"failed": reason, ...}``)."""
    return "failed" in summary and "splits" not in summary


def tracking_rows(summaries: Mapping[str, Mapping]) -> list[dict]:
    """One row per (variant, split) with :data:`TRACKING_COLUMNS` (and the seed columns when
    a summary has ``seeds``); a failed variant gives rows with only ``status``."""
    rows = []
    for variant, s in summaries.items():
        if is_failed(s):
            for split in s.get("planned_splits") or [""]:
                rows.append({"variant": variant, "split": split, "status": str(s["failed"])})
            continue
        if not is_tracking(s):
            continue
        for split, m in s["splits"].items():
            ci = m.get("mgta_ci95") or [None, None]
            row = {"variant": variant, "split": split, "mgta_ci95_lo": ci[0], "mgta_ci95_hi": ci[1], "status": "ok"}
            for col in TRACKING_COLUMNS:
                if col not in row:
                    row[col] = m.get(col)
            seeds = m.get("seeds")
            if isinstance(seeds, Mapping):
                row["seeds"] = len(seeds.get("seeds") or [])
                for col in SEED_COLUMNS:
                    stats = seeds.get(col) or {}
                    row[f"{col}_seed_mean"], row[f"{col}_seed_std"] = stats.get("mean"), stats.get("std")
            rows.append(row)
    return rows


def extra_columns(rows: list[dict]) -> list[str]:
    """The columns beyond the defined ones that some row needs (seeds, then status)."""
    out = []
    if any("seeds" in r for r in rows):
        out += ["seeds"] + [f"{c}_seed_{k}" for c in SEED_COLUMNS for k in ("mean", "std")]
    if any(str(r.get("status", "ok")) != "ok" for r in rows):
        out.append("status")
    return out


def executor_rows(summaries: Mapping[str, Mapping]) -> list[dict]:
    """One row per executor variant with :data:`EXECUTOR_COLUMNS`."""
    rows = []
    for variant, s in summaries.items():
        if is_tracking(s) or "success_rate" not in s:
            continue  # failed variants are listed with the tracking rows
        rows.append({
            "variant": variant, "tracker": _name(s.get("tracker")), "detector": _name(s.get("detector")),
            "episodes": s.get("episodes"), "successes": s.get("successes"), "success_rate": s.get("success_rate"),
            "object_switches": s.get("object_switches"),
        })
        seeds = s.get("seeds")
        if isinstance(seeds, Mapping) and isinstance(seeds.get("success_rate"), Mapping):
            rows[-1]["seeds"] = len(seeds.get("seeds") or [])
            rows[-1]["success_rate_seed_mean"] = seeds["success_rate"].get("mean")
            rows[-1]["success_rate_seed_std"] = seeds["success_rate"].get("std")
        by_kind = s.get("by_kind") or {}
        for kind in EXECUTOR_KINDS:
            if isinstance(by_kind.get(kind), Mapping):
                rows[-1][f"{kind}_success_rate"] = by_kind[kind].get("success_rate")
    return rows


def to_csv(summaries: Mapping[str, Mapping]) -> str:
    """``table.csv`` text."""
    t_rows, e_rows = tracking_rows(summaries), executor_rows(summaries)
    columns = list(TRACKING_COLUMNS) if t_rows or not e_rows else []
    columns += [c for c in extra_columns(t_rows) if c not in columns]
    if e_rows:
        columns += [c for c in EXECUTOR_COLUMNS if c not in columns]
        columns += [f"{k}_success_rate" for k in EXECUTOR_KINDS if any(f"{k}_success_rate" in r for r in e_rows)]
        if any("success_rate_seed_mean" in r for r in e_rows):
            columns += [c for c in ("seeds", "success_rate_seed_mean", "success_rate_seed_std") if c not in columns]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in t_rows + e_rows:
        writer.writerow({k: ("" if v is None else v) for k, v in row.items()})
    return buf.getvalue()


def _f(v: Any, digits: int = 2) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    if isinstance(v, int):
        return str(v)
    return f"{float(v):.{digits}f}"


def _seed_table(tracking: Mapping[str, Mapping], splits: list[str]) -> list[str]:
    """Mean ± std over seeds of :data:`SEED_COLUMNS`, for the variants run over several seeds."""
    rows = []
    for variant, s in tracking.items():
        for sp in splits if not is_failed(s) else []:
            seeds = (s["splits"].get(sp) or {}).get("seeds")
            if isinstance(seeds, Mapping):
                cells = [variant, sp, str(len(seeds.get("seeds") or []))]
                for col in SEED_COLUMNS:
                    st = seeds.get(col) or {}
                    cells.append(f"{_f(st.get('mean'))} ± {_f(st.get('std'))}")
                rows.append("| " + " | ".join(cells) + " |")
    if not rows:
        return []
    head = ["Method", "split", "seeds", "MGTA", "cm", "deg", "coverage"]
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head), *rows, "",
            "Mean ± standard deviation over seeds; the MGTA interval above is the bootstrap over every "
            "sequence of every seed.", ""]


def _by_protocol(m: Mapping, protocol: str) -> tuple[Any, list, Any, Any]:
    """(MGTA, its 95 % interval, cm, deg) of one split summary under ``protocol`` (strict or
    published), whichever of the two the run made its headline."""
    suffix = "" if m.get("protocol", "strict") == protocol else f"_{protocol}"
    return (m.get(f"mgta{suffix}"), m.get(f"mgta{suffix}_ci95") or [None, None],
            m.get(f"trans_err_cm{suffix}"), m.get(f"rot_err_deg{suffix}"))


def _protocols_table(tracking: Mapping[str, Mapping], splits: list[str]) -> list[str]:
    """Strict and published MGTA side by side, for summaries that carry both (else nothing)."""
    rows = []
    for variant, s in tracking.items():
        for sp in splits if not is_failed(s) else []:
            m = s["splits"].get(sp)
            if m is None or "mgta_published" not in m and "mgta_strict" not in m:
                continue
            cells = [variant, sp]
            for protocol in ("strict", "published"):
                mgta, ci, cm, deg = _by_protocol(m, protocol)
                cells += [f"{_f(mgta)} [{_f(ci[0])}, {_f(ci[1])}]", _f(cm), _f(deg)]
            rows.append("| " + " | ".join(cells) + " |")
    if not rows:
        return []
    head = ["Method", "split", "strict MGTA", "cm", "deg", "published MGTA", "cm", "deg"]
    return ["| " + " | ".join(head) + " |", "|" + "---|" * len(head), *rows, "",
            "Both protocols (docs/evaluation.md): strict, 3 cm / 30 deg with symmetry and visibility; "
            "published, 10 cm / 30 deg as TrackEval's CLEAR, per-sequence MOTA averaged.", ""]


def _splits_in_order(summaries: Mapping[str, Mapping]) -> list[str]:
    seen: list[str] = []
    for s in summaries.values():
        if is_tracking(s):
            seen.extend(k for k in s["splits"] if k not in seen)
        elif is_failed(s):
            seen.extend(k for k in s.get("planned_splits") or [] if k not in seen)
    return seen


def to_markdown(summaries: Mapping[str, Mapping], title: str = "") -> str:
    """``table.md``: Table-1 layout (a row per variant; MGTA [95% CI] / cm / deg per split),
    then per-split details (coverage, detector recall, switches, ms per frame), then executor results."""
    lines: list[str] = [f"# {title}", ""] if title else []
    splits = _splits_in_order(summaries)
    tracking = {v: s for v, s in summaries.items() if is_tracking(s) or is_failed(s)}
    if tracking:
        head = ["Method"] + [h for sp in splits for h in (f"{sp} MGTA ↑", "cm ↓", "deg ↓")]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for variant, s in tracking.items():
            if is_failed(s):
                lines.append(f"| {variant} | {s['failed']} |" + " |" * (len(head) - 2))
                continue
            cells = [variant]
            for sp in splits:
                m = s["splits"].get(sp)
                if m is None:
                    cells += ["", "", ""]
                    continue
                ci = m.get("mgta_ci95") or [None, None]
                cells += [f"{_f(m.get('mgta'))} [{_f(ci[0])}, {_f(ci[1])}]", _f(m.get("trans_err_cm")), _f(m.get("rot_err_deg"))]
            lines.append("| " + " | ".join(cells) + " |")
        lines += ["", "MGTA with its 95% bootstrap interval over sequences; cm / deg: mean translation / rotation "
                  "error to the target's own ground truth (per sequence, then over sequences).", ""]
        head = ["Method", "split", "coverage", "detector recall", "IDSW", "object switches", "switched targets",
                "detector ms/frame", "tracker ms/frame", "sequences", "frames"]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for variant, s in tracking.items():
            for sp in splits if not is_failed(s) else []:
                m = s["splits"].get(sp)
                if m is None:
                    continue
                lines.append("| " + " | ".join([
                    variant, sp, _f(m.get("coverage")), _f(m.get("detector_recall")), _f(m.get("idsw")),
                    _f(m.get("object_switches")), _f(m.get("switched_targets")), _f(m.get("detector_ms_per_frame"), 1),
                    _f(m.get("tracker_ms_per_frame"), 1), _f(m.get("sequences")), _f(m.get("frames")),
                ]) + " |")
        lines.append("")
        lines += _protocols_table(tracking, splits)
        lines += _seed_table(tracking, splits)
    e_rows = executor_rows(summaries)
    if e_rows:
        kinds = [k for k in EXECUTOR_KINDS if any(f"{k}_success_rate" in r for r in e_rows)]
        head = ["Method", "tracker", "detector", "episodes", "successes", "success rate", "object switches"]
        head += [f"{k} success rate" for k in kinds]
        lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for r in e_rows:
            cells = [r["variant"], r["tracker"], r["detector"], _f(r["episodes"]), _f(r["successes"]),
                     _f(r["success_rate"]), _f(r["object_switches"])]
            cells += [_f(r.get(f"{k}_success_rate")) for k in kinds]
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)
