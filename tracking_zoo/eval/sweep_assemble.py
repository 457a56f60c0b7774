"""A sweep variant's run folder, put together from its runs (one per split and seed).

``<variant>/`` gets what ``tz run`` writes for the variant: ``config.yaml``,
``plugins.json``, ``per_sequence.csv`` (every run's rows; a ``seed`` column
when there are several seeds), ``recording.rrd`` (the first seed's splits),
``log.txt`` and, last, ``summary.json``. With one seed a split's metrics are
the run's own. With several, a split's counts are summed over seeds, its
ratios and means pooled over every sequence of every seed, MGTA and its 95%
bootstrap interval computed over all those sequences, and ``seeds`` holds
each headline metric's mean and standard deviation (ddof 1) over the seeds.
A variant with a failed run gets ``error.txt`` (``failed: <run>: <reason>``)
instead; one whose runs did not all start (``sweep.fail_fast``) gets
``not run: ...``.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import atomic_write_text
from ..runs import RunDir
from .sweep_tasks import ERROR, SUMMARY, is_complete

#: metrics whose mean +- std over seeds the tables give
SEED_METRICS = ("mgta", "trans_err_cm", "rot_err_deg", "coverage", "detector_recall", "switched_targets")
_BY_GT = ("coverage", "detector_recall")
_BY_FRAMES = ("detector_ms_per_frame", "tracker_ms_per_frame")


def _read_csv(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _num(v: Any) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return float("nan")


def _mean(values: Sequence[float], weights: Sequence[float] | None = None) -> float | None:
    v = np.array([_num(x) for x in values], dtype=np.float64)
    w = np.ones_like(v) if weights is None else np.array(weights, dtype=np.float64)
    ok = np.isfinite(v) & (w > 0)
    return float(np.sum(v[ok] * w[ok]) / np.sum(w[ok])) if ok.any() else None


def seed_stats(values: Sequence[Any]) -> dict:
    """``{"mean", "std" (ddof 1; 0 for one seed), "per_seed"}`` of one metric's per-seed values."""
    v = np.array([_num(x) for x in values], dtype=np.float64)
    ok = v[np.isfinite(v)]
    mean = float(ok.mean()) if ok.size else None
    std = float(ok.std(ddof=1)) if ok.size > 1 else (0.0 if ok.size else None)
    return {"mean": mean, "std": std, "per_seed": [None if not math.isfinite(x) else float(x) for x in v]}


def pool_seeds(per_seed: list[dict], seq_rows: list[dict], seeds: list[int], samples: int, seed: int) -> dict:
    """One split's metrics over several seeds' runs (see the module docstring).

    Takes each seed's split summary, the per_sequence.csv rows of all of them, the seeds,
    and the bootstrap's resamples and seed; returns the pooled split summary.
    """
    from .bootstrap import bootstrap_mean_ci, bootstrap_mgta_ci, mgta

    out: dict[str, Any] = dict(per_seed[0])
    gts = [float(d.get("num_gt") or 0) for d in per_seed]
    frames = [float(d.get("frames") or 0) for d in per_seed]
    for key, first in per_seed[0].items():
        values = [d.get(key) for d in per_seed]
        if isinstance(first, bool) or isinstance(first, (str, list, dict)) or first is None and not any(
                isinstance(x, (int, float)) for x in values):
            continue
        if isinstance(first, int) and all(isinstance(x, int) and not isinstance(x, bool) for x in values):
            out[key] = int(sum(values))
        else:
            out[key] = _mean(values, gts if key in _BY_GT else frames if key in _BY_FRAMES else None)
    errors = np.array([_num(r["fn"]) + _num(r["fp"]) + _num(r["idsw"]) for r in seq_rows])
    num_gt = np.array([_num(r["num_gt"]) for r in seq_rows])
    strict = (mgta(errors.sum(), num_gt.sum()), list(bootstrap_mgta_ci(errors, num_gt, samples, seed)))
    pub_values = np.array([_num(r.get("mgta_published")) for r in seq_rows])
    pub_values = pub_values[np.isfinite(pub_values)]
    published = (float(pub_values.mean()), list(bootstrap_mean_ci(pub_values, samples, seed))) if pub_values.size else None
    headline = published if out.get("protocol") == "published" and published else strict
    out["mgta"], out["mgta_ci95"] = headline
    if "mgta_strict" in out:
        out["mgta_strict"], out["mgta_strict_ci95"] = strict
    if published and "mgta_published" in out:
        out["mgta_published"], out["mgta_published_ci95"] = published
    out["seeds"] = {"seeds": list(seeds), **{m: seed_stats([d.get(m) for d in per_seed]) for m in SEED_METRICS
                                             if m in per_seed[0]}}
    return out


def _summary(summaries: list[dict], runs: list, multi_seed: bool, seq_rows: dict, samples: int) -> dict:
    first = summaries[0]
    if not all(r.split for r in runs):  # an executor or detector evaluation: the first seed's, with the seeds' spread
        out = dict(first)
        if multi_seed:
            seeds = [r.seed for r in runs]
            out["seeds"] = {"seeds": seeds, **{k: seed_stats([s.get(k) for s in summaries])
                                               for k in ("success_rate",) if k in first}}
        return out
    out = {k: v for k, v in first.items() if k != "splits"}
    seeds = list(dict.fromkeys(r.seed for r in runs))
    splits: dict[str, Any] = {}
    for r, s in zip(runs, summaries):
        splits.setdefault(r.split, []).append(s["splits"][r.split])
    out["splits"] = {}
    for split, per_seed in splits.items():
        if multi_seed:
            out["splits"][split] = pool_seeds(per_seed, seq_rows[split], seeds, samples, seeds[0])
        else:
            out["splits"][split] = per_seed[0]
    if multi_seed:
        out["seeds"] = seeds
    return out


def _mark(vdir: Path, text: str) -> None:
    vdir.mkdir(parents=True, exist_ok=True)
    (vdir / SUMMARY).unlink(missing_ok=True)
    atomic_write_text(vdir / ERROR, text.rstrip() + "\n")


def assemble_variant(vdir: Path, cfg, runs: list, multi_seed: bool) -> bool:
    """Write the variant's run folder from its runs when all are complete (returns True),
    else its ``error.txt`` (returns False). ``cfg``: the variant's composed config."""
    from omegaconf import OmegaConf

    from .recording import merge_runs
    from .runner import eval_settings

    vdir = Path(vdir)
    if not all(is_complete(r.folder, r.id) for r in runs):
        failed = [r for r in runs if (r.folder / ERROR).is_file() and not (r.folder / SUMMARY).is_file()]
        if failed:
            reason = (failed[0].folder / ERROR).read_text().splitlines()[0].removeprefix("failed: ")
            _mark(vdir, f"failed: {failed[0].name}: {reason}")
        else:
            _mark(vdir, "not run: the sweep stopped before this variant finished (sweep.fail_fast, or interrupted)")
        return False
    if (vdir / SUMMARY).is_file() and (vdir / SUMMARY).stat().st_mtime_ns >= max(
            (r.folder / SUMMARY).stat().st_mtime_ns for r in runs):
        return True  # assembled after its last run finished: as it is
    summaries = [json.loads((r.folder / SUMMARY).read_text()) for r in runs]
    out = RunDir(vdir)
    first_seed = runs[0].seed
    plain = OmegaConf.to_container(cfg, resolve=True)
    plain["seed"] = first_seed
    out.write_text("config.yaml", OmegaConf.to_yaml(OmegaConf.create(plain)))
    shutil.copyfile(runs[0].folder / "plugins.json", vdir / "plugins.json")
    rows, seq_rows, columns = [], {}, []
    for r in runs:
        part = _read_csv(r.folder / "per_sequence.csv")
        columns = columns or (list(part[0].keys()) if part else [])
        for row in part:
            rows.append({**row, "seed": r.seed} if multi_seed else row)
        seq_rows.setdefault(r.split, []).extend(part)
    tracking = all(r.split for r in runs)
    if not tracking:  # not a tracking run: its files as they are
        for f in runs[0].folder.iterdir():
            if f.is_file() and f.name not in (SUMMARY, "fingerprint.json", "config.yaml", "plugins.json"):
                shutil.copyfile(f, vdir / f.name)
    elif rows:
        out.write_csv("per_sequence.csv", rows, columns + (["seed"] if multi_seed else []))
    recordings = [r.folder / "recording.rrd" for r in runs if r.seed == first_seed and (r.folder / "recording.rrd").is_file()]
    if recordings and tracking:
        merge_runs(recordings, out.recording_path)
    logs = [f"== {r.name}\n" + ((r.folder / "log.txt").read_text() if (r.folder / "log.txt").is_file() else "") for r in runs]
    out.write_text("log.txt", "".join(logs))
    samples = eval_settings(cfg).bootstrap_samples if tracking else 0
    (vdir / ERROR).unlink(missing_ok=True)
    out.write_summary(_summary(summaries, runs, multi_seed, seq_rows, samples))
    return True
