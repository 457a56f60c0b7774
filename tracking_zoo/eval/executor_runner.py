"""Executor experiments (``mode: executor``): build the plugins, run the episodes, write the results.

Writes ``episodes.csv`` (one row per episode: outcome, reason, fault counts, timings),
``recording.rrd`` (the episodes' recordings merged, each under ``/episode_NNN``; the per-episode
files stay under ``recordings/``) and, last, ``summary.json``::

    {"experiment", "executor": {"name", "motion", "tick_mode", "episodes_per_scene"}, "detector": {"name", "num_grasps"},
     "tracker": {"name", ...}, "episodes", "successes", "success_rate", "object_switches",
     "per_object": {"<object>": {"episodes", "successes"}},
     "by_kind": {"single" | "multi": {"episodes", "successes", "success_rate"}},
     "per_scene": {"<scene>": {"episodes", "successes"}}, "reasons": {"<reason>": count},
     "wall_s_per_episode": {"mean", "max"}}
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from ..config import plugin_summary
from ..errors import ConfigError


def _block(cfg: DictConfig, key: str) -> DictConfig:
    block = cfg.get(key)
    if block is None or block.get("name") is None:
        raise ConfigError(f"an executor experiment needs a '{key}' block with a 'name'")
    return block


def summarize(experiment: str, cfg: DictConfig, rows: Sequence[Mapping[str, Any]]) -> dict:
    """The executor summary (docs/definitions.md) (plus breakdowns) from the episode rows."""
    def count(sel: Sequence[Mapping[str, Any]]) -> dict:
        n, s = len(sel), sum(bool(r["success"]) for r in sel)
        return {"episodes": n, "successes": s, "success_rate": (s / n) if n else 0.0}

    per_object: dict[str, dict] = {}
    per_scene: dict[str, dict] = {}
    for r in rows:
        for table, key in ((per_object, str(r["object"])), (per_scene, str(r["scene"]))):
            entry = table.setdefault(key, {"episodes": 0, "successes": 0})
            entry["episodes"] += 1
            entry["successes"] += int(bool(r["success"]))
    walls = [float(r["wall_s"]) for r in rows]
    det, trk, ex = cfg.detector, cfg.tracker, cfg.executor
    total = count(rows)
    return {
        "experiment": experiment,
        "executor": {"name": str(ex.name), "motion": str(ex.get("motion", "physics")),
                     "tick_mode": str(ex.get("tick_mode", "measured")),
                     "episodes_per_scene": int(ex.get("episodes", 0))},
        "detector": plugin_summary("detector", det),
        "tracker": plugin_summary("tracker", trk),
        "episodes": total["episodes"],
        "successes": total["successes"],
        "success_rate": total["success_rate"],
        "object_switches": int(sum(int(r.get("object_switches", 0)) for r in rows)),
        "per_object": per_object,
        "by_kind": {k: count([r for r in rows if r.get("kind") == k]) for k in ("single", "multi")
                    if any(r.get("kind") == k for r in rows)},
        "per_scene": per_scene,
        "reasons": dict(Counter(str(r["reason"]) for r in rows)),
        "wall_s_per_episode": {"mean": sum(walls) / len(walls) if walls else 0.0, "max": max(walls, default=0.0)},
    }


def merge_recordings(run_path: Path, rows: Sequence[Mapping[str, Any]], out: Path) -> Path | None:
    """Merge the per-episode recordings into ``out``, each under ``/episode_NNN`` (temp + rename)."""
    from .recording import prefixed_chunks, write_chunks

    files = {f"episode_{int(r['episode']):03d}": run_path / str(r["recording"]) for r in rows if r.get("recording")}
    files = {name: p for name, p in files.items() if p.is_file()}
    if not files:
        return None
    chunks = (chunk for _, _, chunk in prefixed_chunks(files))
    return write_chunks(chunks, out, "tracking_zoo_executor", f"executor-{run_path.name}")


def run_executor(cfg: DictConfig, run_dir: Any) -> dict:
    """Run ``cfg.executor`` with ``cfg.detector`` and ``cfg.tracker``; write episodes.csv, recording.rrd, summary.json."""
    from ..config import build

    detector = build("detector", _block(cfg, "detector"))
    tracker = build("tracker", _block(cfg, "tracker"))
    executor = build("executor", _block(cfg, "executor"))
    run_dir.log(f"executor {cfg.executor.name}: detector {cfg.detector.name}, tracker {cfg.tracker.name}")
    rows = executor.run(detector, tracker, run_dir.path, int(cfg.seed))
    run_dir.write_csv("episodes.csv", rows)
    for r in rows:
        run_dir.log(f"episode {r['episode']} {r['scene']} ({r['object']}): {r['reason']} in {float(r['wall_s']):.1f} s")
    if any(r.get("recording") for r in rows):
        merge_recordings(run_dir.path, rows, run_dir.path / "recording.rrd")
    summary = summarize(str(cfg.experiment), cfg, rows)
    run_dir.write_summary(summary)
    return summary
