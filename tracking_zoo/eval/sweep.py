"""Sweeps: every variant of a sweep file, one after another, then one table.

A sweep file (read by :func:`tracking_zoo.config.load_sweep`) names a base
experiment and variants, each a list of ``key=value`` overrides of the base.
``run_sweep`` writes ``runs/<sweep>/<stamp>/`` holding one run folder per
variant (``<variant>/``), ``sweep.json`` (what was run), ``table.md``,
``table.csv`` and ``compare.rrd``. With ``resume`` it finishes the sweep in an
existing folder, skipping variants whose run folder is complete (has its
summary.json) and redoing incomplete ones. Overrides apply in the order: the
sweep's common ``overrides``, the variant's, then the command line's.
Variants that differ only in the tracker share detections through the
detection cache (:mod:`tracking_zoo.eval.detection_cache`).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from ..errors import ConfigError
from ..progress import status
from ..runs import RunDir, atomic_write_text

SUMMARY = "summary.json"


def run_sweep(sweep_path: str | Path, overrides: list[str] | None = None, resume: Path | None = None) -> Path:
    """Run (or finish, with ``resume``) a sweep; returns the sweep folder."""
    from ..config import compose, load_sweep
    from ..experiment import execute

    name, base, variants, common = load_sweep(sweep_path)
    overrides = list(overrides or [])
    if resume is not None:
        folder = Path(resume)
        if not folder.is_dir():
            raise ConfigError(f"--resume {folder}: no such sweep folder")
        stored = folder / "sweep.json"
        if stored.is_file() and not overrides:
            overrides = list(json.loads(stored.read_text()).get("overrides", []))
    # Compose every variant first: a bad override fails before hours of work.
    configs = {}
    for variant, ovr in variants.items():
        try:
            configs[variant] = compose(base, common + ovr + overrides)
        except ConfigError as exc:
            raise ConfigError(f"sweep {name}, variant '{variant}': {exc}") from None
    if resume is None:
        folder = RunDir.create(name).path
    doc = {"sweep": name, "file": str(Path(sweep_path).resolve()), "base": str(base), "variants": variants,
           "common_overrides": common, "overrides": overrides}
    atomic_write_text(folder / "sweep.json", json.dumps(doc, indent=2) + "\n")

    for i, (variant, cfg) in enumerate(configs.items(), 1):
        vdir = folder / variant
        if (vdir / SUMMARY).is_file():
            status(f"sweep {name}: {variant} ({i}/{len(configs)}) is complete, skipped")
            continue
        if vdir.exists():
            shutil.rmtree(vdir)  # an interrupted run: start it again
        status(f"sweep {name}: {variant} ({i}/{len(configs)})")
        execute(cfg, RunDir.create(str(cfg.experiment), path=vdir))

    write_outputs(folder, list(variants), title=name)
    return folder


def write_outputs(folder: Path, variants: list[str], title: str = "") -> None:
    """``table.md``, ``table.csv`` and ``compare.rrd`` of the variants' runs in ``folder``."""
    from .table import to_csv, to_markdown

    summaries = {v: json.loads((folder / v / SUMMARY).read_text()) for v in variants if (folder / v / SUMMARY).is_file()}
    atomic_write_text(folder / "table.md", to_markdown(summaries, title))
    atomic_write_text(folder / "table.csv", to_csv(summaries))
    recordings = {v: folder / v / "recording.rrd" for v in summaries if (folder / v / "recording.rrd").is_file()}
    if recordings:
        from .recording import compare

        compare(recordings, folder / "compare.rrd")
