"""Comparisons of any runs and sweeps (``tz compare``): one table, ``compare.rrd`` and ``report.html``.

Each argument is a run folder (with ``summary.json``) or a sweep folder (with
``sweep.json``; its variants' run folders are taken in the sweep's order). Every
run gets a label that is unique among them and usable as an entity root: the
variant or experiment name, lengthened by its parent folders only where two
runs would share it. The comparison folder ``runs/compare/<stamp>/`` holds:

- ``table.csv`` / ``table.md``: a row per run and split, with ``run``, ``split``,
  ``folder``, then every config key whose value differs between the runs (a
  column each, flattened as ``tracker.name``), then the sweep table's metric
  columns (executor runs: the executor columns);
- ``compare.rrd``: every run's recording under its own entity root, with the
  layout of :func:`tracking_zoo.eval.recording.layout`;
- ``report.html`` with ``figures/*.png`` (:mod:`tracking_zoo.eval.report`).
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..runs import RunDir, atomic_write_text
from .fingerprint import flatten
from .recording import compare
from .report import write_report
from .table import cell, executor_rows, metric_columns, tracking_rows

SUMMARY = "summary.json"
#: keys that differ between any two runs and say nothing about the method
IGNORED_KEYS = ("experiment",)


def runs_of(path: Path) -> list[Path]:
    """The run folders an argument names: itself (a run) or a sweep's variants in order."""
    path = Path(path)
    if (path / "sweep.json").is_file():
        variants = list(json.loads((path / "sweep.json").read_text()).get("variants") or {})
        found = [path / v for v in variants if (path / v / SUMMARY).is_file()]
        if not found:
            raise ConfigError(f"{path}: a sweep folder with no finished variant (no <variant>/summary.json)")
        return found
    if (path / SUMMARY).is_file():
        return [path]
    if path.is_dir():
        raise ConfigError(f"{path}: neither a run folder (no summary.json) nor a sweep folder (no sweep.json)")
    raise ConfigError(f"{path}: no such folder")


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "run"


def labels(folders: list[Path]) -> dict[str, Path]:
    """``{label: folder}``: each run's last folder name, lengthened with its parents' names
    (joined by ``.``) until the labels are unique; only letters, digits, ``_ . -``."""
    depth = {f: 1 for f in folders}

    def label(f: Path) -> str:
        parts = f.resolve().parts[-depth[f]:]
        return _safe(".".join(parts))

    for _ in range(8):
        names = [label(f) for f in folders]
        clashes = {n for n in names if names.count(n) > 1}
        if not clashes:
            break
        for f in folders:
            if label(f) in clashes:
                depth[f] += 1
    out: dict[str, Path] = {}
    for f in folders:
        name, n = label(f), 2
        while name in out:
            name, n = f"{label(f)}-{n}", n + 1
        out[name] = f
    return out


def _config(folder: Path) -> dict:
    import yaml

    path = folder / "config.yaml"
    return flatten(yaml.safe_load(path.read_text()) or {}) if path.is_file() else {}


def differing_keys(configs: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Flat config keys whose values are not the same in every run, sorted.

    Where runs use different plugins for a block (``tracker.name`` differs), a plugin's
    option is listed only when it differs between runs of that same plugin; a key that
    some runs lack and the others agree on (an option added in a later version) is left out.
    """
    def values(key: str, among: list[Mapping[str, Any]]) -> set[str]:
        return {json.dumps(c[key], sort_keys=True, default=str) for c in among if key in c}

    runs = list(configs.values())
    keys = sorted({k for c in runs for k in c})
    blocks = {k[: -len(".name")] for k in keys if k.endswith(".name") and len(values(k, runs)) > 1}
    out = []
    for key in keys:
        if key in IGNORED_KEYS:
            continue
        block = next((b for b in blocks if key.startswith(b + ".") and key != f"{b}.name"), None)
        if block is None:
            differs = len(values(key, runs)) > 1
        else:  # compare the option only among the runs of each plugin
            groups: dict[str, list] = {}
            for c in runs:
                groups.setdefault(str(c.get(f"{block}.name")), []).append(c)
            differs = any(len(values(key, g)) > 1 for g in groups.values())
        if differs:
            out.append(key)
    return out


def table_rows(runs: Mapping[str, Path]) -> tuple[list[dict], list[str], dict[str, dict]]:
    """(rows, columns, summaries) of the comparison table (see the module docstring)."""
    summaries = {name: json.loads((f / SUMMARY).read_text()) for name, f in runs.items()}
    configs = {name: _config(f) for name, f in runs.items()}
    diff = differing_keys(configs)
    rows = []
    for row in tracking_rows(summaries) + executor_rows(summaries):
        name = row.pop("variant")
        cfg = configs[name]
        head = {"run": name, "split": row.pop("split", ""), "folder": str(runs[name])}
        head.update({k: cfg.get(k, "") for k in diff})
        rows.append({**head, **row})
    metrics = [c for c in metric_columns() if any(c in r for r in rows)]
    return rows, ["run", "split", "folder", *diff, *metrics], summaries


def to_csv(rows: list[dict], columns: list[str]) -> str:
    """CSV text of the rows (missing and None values empty)."""
    import csv
    import io

    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: "" if r.get(k) is None else r.get(k) for k in columns})
    return buf.getvalue()


def to_markdown(rows: list[dict], columns: list[str]) -> str:
    """``table.md`` text (without the folder column)."""
    cols = [c for c in columns if c != "folder"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(cell(r.get(c)) for c in cols) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def compare_runs(paths: list[Path], out: Path | None = None) -> Path:
    """Write the comparison of the runs and sweeps at ``paths`` into ``out`` (default a new
    ``runs/compare/<stamp>/``); returns the comparison folder."""
    if not paths:
        raise ConfigError("tz compare: name at least one run or sweep folder")
    folders = [f for p in paths for f in runs_of(Path(p))]
    runs = labels(folders)
    rows, columns, summaries = table_rows(runs)
    folder = RunDir.create("compare", path=out).path
    atomic_write_text(folder / "table.csv", to_csv(rows, columns))
    atomic_write_text(folder / "table.md", to_markdown(rows, columns))
    recordings = {name: f / "recording.rrd" for name, f in runs.items() if (f / "recording.rrd").is_file()}
    if recordings:
        compare(recordings, folder / "compare.rrd")
    write_report(folder, rows, columns, summaries, runs)
    return folder
