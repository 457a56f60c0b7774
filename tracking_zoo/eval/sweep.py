"""Sweeps: every variant of a sweep file, over its splits and seeds, then one table.

A sweep file (read by :func:`tracking_zoo.config.load_sweep`) names a base
experiment and variants, each a list of ``key=value`` overrides of the base.
Overrides apply in the order: the sweep's common ``overrides``, the
variant's, then the command line's. Keys under ``sweep.`` set how the sweep
runs (:class:`SweepSettings`; in the common overrides or on the command line).

One *run* is a (variant, split, seed): ``<sweep folder>/<variant>/parts/<split>-seed<k>/``,
a run folder of its own with ``fingerprint.json``. When every run of a variant is
done, ``<variant>/`` is assembled into the variant's run folder (summary.json over
its splits, and over its seeds when there are several; see
:mod:`tracking_zoo.eval.sweep_assemble`). The sweep folder also holds ``sweep.json``
(what was run, with each run's fingerprint document), ``events.log``,
``table.md``, ``table.csv`` and ``compare.rrd``.

Before the runs fan out, every split's data is prepared and every detection cache
the runs need is filled, once each, so no two runs generate or detect the same
frames. ``--resume`` reruns only the runs without a complete summary.json for their
fingerprint id and refuses a folder whose sweep changed. A run that raises leaves
``error.txt`` and a failed row; the others go on unless ``sweep.fail_fast``.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

from ..errors import ConfigError, did_you_mean
from ..progress import status
from ..runs import RunDir, atomic_write_text
from .fingerprint import document, fingerprint_id, first_difference
from .sweep_assemble import assemble_variant
from .sweep_ray import run_ray
from .sweep_tasks import (ERROR, SUMMARY, detection_jobs, fill_detections, is_complete, log_event, logged,
                          run_unit)

BACKENDS = ("local", "ray")
PARTS = "parts"


@dataclass
class SweepSettings:
    """How a sweep runs (keys ``sweep.<field>``).

    backend: ``local`` (one run after another in this process) or ``ray`` (one Ray task per run).
    address: a Ray cluster to join (else ``RAY_ADDRESS``; else a local cluster on 127.0.0.1).
    seeds: run every variant once per seed (``seed=<k>``); None: the config's seed only.
    fail_fast: stop at the first failed run.
    num_cpus: CPUs reserved by each Ray task.
    variants: run only these of the sweep file's variants (None: all of them).
    """

    backend: str = "local"
    address: str | None = None
    seeds: list[int] | None = None
    fail_fast: bool = False
    num_cpus: float = 1.0
    variants: list[str] | None = None


@dataclass
class Run:
    """One (variant, split, seed) of a sweep: its plain resolved config, folder and fingerprint."""

    variant: str
    split: str
    seed: int
    config: dict
    folder: Path
    doc: dict = field(repr=False)
    id: str = ""

    @property
    def name(self) -> str:
        """``<variant>/<split>-seed<k>`` (``<variant>/seed<k>`` without a split)."""
        return f"{self.variant}/{self.folder.name}"


def split_overrides(overrides: list[str]) -> tuple[list[str], list[str]]:
    """(``sweep.*`` overrides, the others)."""
    mine = [o for o in overrides if o.split("=", 1)[0].strip().startswith("sweep.")]
    return mine, [o for o in overrides if o not in mine]


def parse_settings(overrides: list[str]) -> SweepSettings:
    """:class:`SweepSettings` from ``sweep.key=value`` strings (later ones win); ConfigError on a bad one."""
    names = [f.name for f in fields(SweepSettings)]
    values: dict[str, Any] = {}
    for item in overrides:
        if "=" not in item:
            raise ConfigError(f"sweep override '{item}' is not key=value")
        key, raw = item.split("=", 1)
        key = key.strip()[len("sweep."):]
        if key not in names:
            raise ConfigError(f"unknown sweep key 'sweep.{key}'.{did_you_mean(key, names)} Valid: "
                              + ", ".join(f"sweep.{n}" for n in names))
        values[key] = yaml.safe_load(raw) if raw.strip() else None
    s = SweepSettings(**values)
    if s.backend not in BACKENDS:
        raise ConfigError(f"sweep.backend must be one of {', '.join(BACKENDS)}; got '{s.backend}'")
    if s.seeds is not None:
        seeds = s.seeds if isinstance(s.seeds, list) else [s.seeds]
        if not seeds or not all(isinstance(k, int) and not isinstance(k, bool) for k in seeds) or len(set(seeds)) != len(seeds):
            raise ConfigError(f"sweep.seeds must be a list of distinct integers, e.g. [0,1,2]; got {s.seeds!r}")
        s.seeds = seeds
    if not isinstance(s.fail_fast, bool):
        raise ConfigError(f"sweep.fail_fast must be true or false; got {s.fail_fast!r}")
    if not isinstance(s.num_cpus, (int, float)) or isinstance(s.num_cpus, bool) or s.num_cpus <= 0:
        raise ConfigError(f"sweep.num_cpus must be a number > 0; got {s.num_cpus!r}")
    if s.address is not None:
        s.address = str(s.address)
    if s.variants is not None:
        chosen = s.variants if isinstance(s.variants, list) else [s.variants]
        if not chosen or not all(isinstance(v, str) for v in chosen):
            raise ConfigError(f"sweep.variants must be a list of variant names, e.g. [gnn,align_only]; got {s.variants!r}")
        s.variants = chosen
    return s


def _data_keys(cfg, variant: str, cache: dict) -> dict[str, str]:
    """``{split: prepared folder name}``, preparing each split's data (once per distinct block)."""
    from ..config import build
    from .detection_cache import split_block

    if cfg.mode != "tracking" or "dataset" not in cfg:
        return {}
    dataset, out = None, {}
    for split in cfg.splits:
        key = json.dumps(split_block(cfg.dataset, split), sort_keys=True, default=str)
        if key not in cache:
            dataset = dataset or build("dataset", cfg.dataset)
            if split not in dataset.splits():
                raise ConfigError(f"variant '{variant}': dataset '{cfg.dataset.name}' has no split '{split}'; "
                                  f"it has: {', '.join(dataset.splits())}")
            status(f"data: {split} of {cfg.dataset.name}")
            folder = dataset.prepare(split)
            cache[key] = Path(folder).name if folder is not None else ""
        out[str(split)] = cache[key]
    return out


def plan(folder: Path, configs: dict, settings: SweepSettings, compose_seed: Callable[[str, int], Any]) -> list[Run]:
    """Every run of the sweep in order (variant, seed, split), with fingerprints; prepares the data.

    ``configs``: {variant: composed config}; ``compose_seed(variant, seed)`` composes a variant
    with ``seed=<seed>`` (so that ``${seed}`` interpolations follow the seed).
    """
    from omegaconf import OmegaConf

    runs, data_cache = [], {}
    for variant, cfg in configs.items():
        for seed in settings.seeds or [int(cfg.seed)]:
            scfg = cfg if int(cfg.seed) == seed else compose_seed(variant, seed)
            keys = _data_keys(scfg, variant, data_cache)
            for split in [str(s) for s in scfg.splits] if scfg.mode == "tracking" else [""]:
                plain = OmegaConf.to_container(scfg, resolve=True)
                if split:
                    plain["splits"] = [split]
                doc = json.loads(json.dumps(document(plain, {split: keys[split]} if split else {}), default=str))
                part = f"{split}-seed{seed}" if split else f"seed{seed}"
                runs.append(Run(variant, split, int(seed), plain, folder / variant / PARTS / part, doc, fingerprint_id(doc)))
    return runs


def check_resume(folder: Path, stored: dict, runs: list[Run]) -> None:
    """ConfigError naming the variant and key when the sweep in ``folder`` is not the one planned."""
    hint = "Resume with the sweep file and overrides it was started with, or start a new sweep."
    old = stored.get("runs") or {}
    new = {r.name: r for r in runs}
    old_variants = {o["variant"] for o in old.values()}
    new_variants = {r.variant for r in runs}
    for v in sorted(old_variants ^ new_variants):
        what = "is new" if v in new_variants else "is gone from the sweep"
        raise ConfigError(f"--resume {folder}: the sweep changed: variant '{v}' {what}. {hint}")
    for name in list(old) + [n for n in new if n not in old]:
        if name not in new or name not in old:
            v = (old.get(name) or {}).get("variant") or new[name].variant
            raise ConfigError(f"--resume {folder}: the sweep changed: variant '{v}', key 'sweep.seeds' or 'splits' "
                              f"(run {name} {'is new' if name in new else 'is gone'}). {hint}")
        run = new[name]
        if old[name]["id"] != run.id:
            diff = first_difference(old[name]["fingerprint"], run.doc) or ("(fingerprint)", "?", "?")
            raise ConfigError(f"--resume {folder}: the sweep changed: variant '{run.variant}', key '{diff[0]}': "
                              f"{diff[1]!r} then, {diff[2]!r} now. {hint}")


def _environment() -> dict[str, str]:
    return {k: os.environ[k] for k in ("TRACKING_ZOO_DATA", "TRACKING_ZOO_PLUGINS")
            if k in os.environ}


def run_local(todo: list[Run], folder: Path, settings: SweepSettings) -> list[dict]:
    """Run the runs one after another in this process; returns their results."""
    env, cwd = _environment(), os.getcwd()
    for config, split in detection_jobs(todo):
        status(f"detections: {config['detector']['name']} on {split}")
        fill_detections(config, split, env, cwd)
    results = []
    for i, r in enumerate(todo, 1):
        status(f"sweep: {r.name} ({i}/{len(todo)})")
        res = run_unit(r.config, str(r.folder), r.id, r.name, str(folder), env, cwd)
        results.append(res)
        if res["status"] == "failed":
            status(f"sweep: {r.name} failed: {res['reason']}")
            if settings.fail_fast:
                break
    return results


def read_stored(folder: Path) -> tuple[Path, dict]:
    """(the folder, its ``sweep.json`` or {}) of a sweep to resume; ConfigError when there is no such folder."""
    if not folder.is_dir():
        raise ConfigError(f"--resume {folder}: no such sweep folder")
    stored = json.loads((folder / "sweep.json").read_text()) if (folder / "sweep.json").is_file() else {}
    return folder, stored


def chosen_variants(variants: dict[str, list[str]], settings: SweepSettings, sweep_path: str | Path) -> dict[str, list[str]]:
    """The variants ``sweep.variants`` picks (all when unset), in its order; ConfigError naming an unknown one."""
    if settings.variants is None:
        return variants
    unknown = [v for v in settings.variants if v not in variants]
    if unknown:
        raise ConfigError(f"sweep.variants: '{unknown[0]}' is not a variant of {sweep_path}."
                          f"{did_you_mean(unknown[0], list(variants))} Variants: {', '.join(variants)}")
    return {v: variants[v] for v in settings.variants}


def legacy_finished(folder: Path, variants: dict) -> set[str]:
    """The finished variants of a folder from before per-run fingerprints: they stand as they are,
    now and in later resumes (``legacy_done``); its unfinished ones are removed, to start again in
    the new layout."""
    done = {v for v in variants if (folder / v / SUMMARY).is_file() and not (folder / v / PARTS).is_dir()}
    for v in variants:
        if v not in done and (folder / v).exists():
            shutil.rmtree(folder / v)
    return done


def pending(folder: Path, runs: list[Run], name: str) -> list[Run]:
    """The runs without a complete summary for their fingerprint; each complete one is reported
    skipped and gets the ``done`` line in ``events.log`` that a kill -9 may have cut off."""
    todo = [r for r in runs if not is_complete(r.folder, r.id)]
    done_logged = logged(folder, "done")
    for r in runs:
        if r not in todo:
            status(f"sweep {name}: {r.name} is complete, skipped")
            if (r.name, r.id) not in done_logged:  # a kill -9 landed between its summary and its "done" line
                log_event(folder, "done", r.name, r.id)
    return todo


def run_sweep(sweep_path: str | Path, overrides: list[str] | None = None, resume: Path | None = None) -> Path:
    """Run (or finish, with ``resume``) a sweep; returns the sweep folder.

    Failed runs do not raise: see :func:`failures` for what failed.
    """
    from ..config import compose, load_sweep

    name, base, variants, common = load_sweep(sweep_path)
    common_sweep, common = split_overrides(common)
    for variant, ovr in variants.items():
        if split_overrides(ovr)[0]:
            raise ConfigError(f"sweep {name}, variant '{variant}': sweep.* keys apply to the whole sweep; "
                              "set them in the sweep's common overrides or on the command line")
    cli_sweep, cli = split_overrides(list(overrides or []))
    stored: dict = {}
    if resume is not None:
        folder, stored = read_stored(Path(resume))
        stored_sweep, stored_cli = split_overrides(list(stored.get("overrides", [])))
        cli = cli or stored_cli
        cli_sweep = stored_sweep + cli_sweep
    settings = parse_settings(common_sweep + cli_sweep)
    variants = chosen_variants(variants, settings, sweep_path)
    # Compose every variant first: a bad override fails before hours of work.
    def compose_seed(variant: str, seed: int | None = None):
        extra = [] if seed is None else [f"seed={seed}"]
        try:
            return compose(base, common + variants[variant] + cli + extra)
        except ConfigError as exc:
            raise ConfigError(f"sweep {name}, variant '{variant}': {exc}") from None

    first_seed = settings.seeds[0] if settings.seeds else None
    configs = {variant: compose_seed(variant, first_seed) for variant in variants}
    if resume is None:
        folder = RunDir.create(name).path
    runs = plan(folder, configs, settings, compose_seed)
    legacy = resume is not None and stored and "runs" not in stored
    if resume is not None and not legacy and stored:
        check_resume(folder, stored, runs)
    doc = {"sweep": name, "file": str(Path(sweep_path).resolve()), "base": str(base), "variants": variants,
           "common_overrides": common, "overrides": cli + cli_sweep, "settings": asdict(settings),
           "runs": {r.name: {"variant": r.variant, "split": r.split, "seed": r.seed, "id": r.id, "fingerprint": r.doc}
                    for r in runs}}
    done = set(stored.get("legacy_done") or [])
    if legacy:
        done = legacy_finished(folder, variants)
    if done:
        doc["legacy_done"] = sorted(done)
        runs = [r for r in runs if r.variant not in done]
    atomic_write_text(folder / "sweep.json", json.dumps(doc, indent=2, default=str) + "\n")

    todo = pending(folder, runs, name)
    if todo:
        if settings.backend == "ray":
            run_ray(todo, folder, settings, _environment())
        else:
            run_local(todo, folder, settings)

    by_variant: dict[str, list[Run]] = {}
    for r in runs:
        by_variant.setdefault(r.variant, []).append(r)
    for variant, vruns in by_variant.items():
        assemble_variant(folder / variant, configs[variant], vruns, settings.seeds is not None and len(settings.seeds) > 1)
    write_outputs(folder, list(variants), title=name)
    return folder


def failures(folder: Path) -> dict[str, str]:
    """``{variant: "failed: <reason>" | "not run: ..."}`` of a sweep folder's variants without a summary."""
    out = {}
    for err in sorted(Path(folder).glob(f"*/{ERROR}")):
        if not (err.parent / SUMMARY).is_file():
            out[err.parent.name] = err.read_text().splitlines()[0].strip()
    return out


def write_outputs(folder: Path, variants: list[str], title: str = "") -> None:
    """``table.md``, ``table.csv`` and ``compare.rrd`` of the variants' runs in ``folder``."""
    from .table import to_csv, to_markdown

    summaries: dict[str, Any] = {}
    failed = failures(folder)
    planned: dict[str, list[str]] = {}
    if (folder / "sweep.json").is_file():
        for r in (json.loads((folder / "sweep.json").read_text()).get("runs") or {}).values():
            planned.setdefault(r["variant"], [])
            if r["split"] and r["split"] not in planned[r["variant"]]:
                planned[r["variant"]].append(r["split"])
    for v in variants:
        if (folder / v / SUMMARY).is_file():
            summaries[v] = json.loads((folder / v / SUMMARY).read_text())
        elif v in failed:
            summaries[v] = {"failed": failed[v], "planned_splits": planned.get(v, [])}
    atomic_write_text(folder / "table.md", to_markdown(summaries, title))
    atomic_write_text(folder / "table.csv", to_csv(summaries))
    recordings = {v: folder / v / "recording.rrd" for v in summaries if (folder / v / "recording.rrd").is_file()}
    if recordings:
        from .recording import compare

        compare(recordings, folder / "compare.rrd")
