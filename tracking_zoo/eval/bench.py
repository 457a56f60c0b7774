"""The detect + track loop's speed, stage by stage: what ``tz bench`` measures.

For every detector and tracker asked for (all registered ones unless narrowed), at
each M (``detector.num_grasps``) and thread count, over the first frames of a
dataset split:

* data: reading a frame and its ground truth from the split (measured once: it
  depends on no plugin);
* detect: ``Detector.detect`` (one untimed call first, as the runner does);
* track: ``Tracker.update`` on the frames after the first (``reset`` is warm-up);
* evaluate: :class:`~tracking_zoo.eval.metrics.SequenceEvaluator.add` on the
  tracker's answers.

Each stage is the median over frames, in ms; the loop's frames per second is
1000 / (data + detect + track + evaluate). The detections of one (detector, M,
threads) are computed once and given to every tracker, so a tracker's row
repeats its detector's detect time. ``nearest`` runs in every bench as the
baseline: each row gives its loop rate and track time as ratios to nearest's
in the same run, which stay comparable on a loaded machine where the absolute
times do not.

Thread counts are set for torch, the BLAS pools (threadpoolctl), open3d, and
every plugin ``Config`` field named ``threads`` or ``num_threads``.

Clouds (``clouds``): ``benchmark``, the experiment's own frames, and ``full``, the same
split rendered as a full-resolution 640 x 480 camera cloud (:data:`FULL_RESOLUTION`: one point
per pixel, 307 200, what a real depth camera gives; moving_synth fills the pixels without a
return with repeats of others); each row names its cloud and the frames' point count. Devices: every plugin with a ``device`` option
runs on the CPU, and, when torch sees CUDA, once more on ``cuda`` (nothing in the CPU path
needs it).
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from omegaconf import DictConfig, OmegaConf

from ..config import build, compose
from ..errors import ConfigError, DataError
from ..frames import Frame, SequenceTruth
from ..grasps import GraspGroup
from ..interfaces import Detections
from ..registry import available, get
from ..timing import timed
from .metrics import SequenceEvaluator

BASELINE = "nearest"
THREAD_FIELDS = ("threads", "num_threads")
CLOUDS = ("benchmark", "full")
#: Dataset settings of the ``full`` cloud: a 640 x 480 image, no workspace crop, no subsampling
#: (moving_synth's keys; a dataset without them cannot give that cloud).
FULL_RESOLUTION = {"height": 480, "num_points": 307200, "workspace_xy": 3.0, "workspace_z": 3.0}


def full_resolution(config: str, overrides: list[str]) -> list[str]:
    """The overrides that make the experiment's dataset give full-resolution camera clouds."""
    block = compose(config, overrides).dataset
    missing = [k for k in FULL_RESOLUTION if k not in block]
    if missing:
        raise ConfigError(f"tz bench: dataset '{block.name}' has no {', '.join(missing)} option(s), so it cannot give "
                          f"the full-resolution cloud; use --clouds benchmark")
    return [f"dataset.{k}={v}" for k, v in FULL_RESOLUTION.items()]


@dataclass
class BenchRow:
    """One (detector, tracker, M, threads) of a bench: median ms per stage, loop rate, ratios to nearest."""

    detector: str
    tracker: str
    num_grasps: int
    threads: int
    frames: int
    cloud: str
    points: int
    device: str
    data_ms: float
    detect_ms: float
    track_ms: float
    evaluate_ms: float
    loop_fps: float
    fps_vs_nearest: float = float("nan")
    track_vs_nearest: float = float("nan")


@contextlib.contextmanager
def thread_limits(n: int) -> Iterator[None]:
    """Run the block with torch, the BLAS pools and open3d limited to ``n`` threads (restored after)."""
    from threadpoolctl import threadpool_limits

    from ..threads import set_open3d_threads

    try:
        import torch
    except ImportError:  # torch is optional for the core
        torch = None
    before = torch.get_num_threads() if torch is not None else None
    if torch is not None:
        torch.set_num_threads(n)
    set_open3d_threads(n)
    try:
        with threadpool_limits(limits=n):
            yield
    finally:
        if torch is not None:
            torch.set_num_threads(before)


def plugin_block(cfg: DictConfig, kind: str, threads: int, device: str | None = None, **values) -> DictConfig:
    """``cfg``'s ``kind`` block with ``values`` set, every thread field set to ``threads`` and, when the
    plugin has a ``device`` option and ``device`` is given, that option set to it."""
    block = OmegaConf.to_container(cfg[kind])
    block.update(values)
    if device is not None and "device" in block:
        block["device"] = device
    for key in THREAD_FIELDS:
        if key in block:
            block[key] = threads
    return OmegaConf.create(block)


def bench_frames(cfg: DictConfig, split: str, count: int) -> tuple[list[Frame], SequenceTruth, GraspGroup, float]:
    """The first ``count`` frames of the split's first sequence (fewer if it is shorter), its truth,
    its references, and the median ms to read one frame with its truth (the data stage)."""
    dataset = build("dataset", cfg.dataset)
    if split not in dataset.splits():
        raise ConfigError(f"tz bench: dataset '{cfg.dataset.name}' has no split '{split}'; it has {', '.join(dataset.splits())}")
    dataset.prepare(split, progress=False)
    seqs = dataset.sequences(split)
    if not seqs:
        raise DataError(f"tz bench: split '{split}' has no sequences")
    seq = seqs[0]  # sequences load lazily: nothing is read yet
    t0 = time.perf_counter()
    truth = seq.truth()
    truth_ms = (time.perf_counter() - t0) * 1e3
    frames, ms = [], []
    it = iter(seq.frames())
    for _ in range(count):
        t0 = time.perf_counter()
        try:
            frame = next(it)
        except StopIteration:
            break
        ms.append((time.perf_counter() - t0) * 1e3)
        frames.append(frame)
    if len(frames) < 2:
        raise DataError(f"tz bench: the first sequence of '{split}' has {len(frames)} frame(s); 2 or more are needed")
    return frames, truth, seq.references, float(np.median(ms)) + truth_ms / len(frames)


def _detect_all(detector, frames: list[Frame]) -> tuple[list[Detections], float]:
    detector.detect(frames[0])  # untimed: imports and first-call caches are not per-frame costs
    dets, ms = zip(*(timed(detector.detect, f) for f in frames))
    return list(dets), float(np.median(ms))


def _track_all(tracker, frames, dets, truth, refs) -> tuple[float, float]:
    tracker.reset(frames[0], dets[0], refs)  # untimed warm-up of reset and update, as in the runner
    tracker.update(frames[0], dets[0])
    tracker.reset(frames[0], dets[0], refs)
    ev = SequenceEvaluator(truth, "bench")
    ev.add(0, frames[0].points, refs, dets[0].grasps)
    track_ms, eval_ms = [], []
    for j in range(1, len(frames)):
        t0 = time.perf_counter()
        out = tracker.update(frames[j], dets[j])
        t1 = time.perf_counter()
        ev.add(j, frames[j].points, out, dets[j].grasps)
        t2 = time.perf_counter()
        track_ms.append((t1 - t0) * 1e3)
        eval_ms.append((t2 - t1) * 1e3)
    return float(np.median(track_ms)), float(np.median(eval_ms))


def plugin_names(cfg: DictConfig, overrides: list[str], kind: str) -> list[str]:
    """The ``kind`` plugins a bench covers: the one ``<kind>.name=`` names, else every registered one
    that runs on a bare cloud (not a detector that ``reads_truth``, such as the oracle)."""
    for item in overrides:
        key, _, value = item.partition("=")
        if key.strip() == f"{kind}.name":
            return [value.strip()]
    return [n for n in available(kind) if not getattr(get(kind, n), "reads_truth", False)]


def devices() -> list[str]:
    """The devices a bench measures: the CPU, and CUDA when torch sees it."""
    try:
        import torch
    except ImportError:
        return ["cpu"]
    return ["cpu", "cuda"] if torch.cuda.is_available() else ["cpu"]


def run_bench(config: str, overrides: list[str], num_grasps: list[int], threads: list[int], frames: int = 12,
              split: str | None = None, log=print, clouds: tuple[str, ...] = ("benchmark",)) -> list[BenchRow]:
    """Measure every (cloud, device, detector, tracker, M, threads); returns the rows (``log`` gets one
    line per row). ``clouds``: names from :data:`CLOUDS`."""
    for c in clouds:
        if c not in CLOUDS:
            raise ConfigError(f"tz bench: unknown cloud {c!r}; one of {', '.join(CLOUDS)}")
    rows: list[BenchRow] = []
    for cloud in clouds:
        over = overrides + (full_resolution(config, overrides) if cloud == "full" else [])
        rows += _bench_cloud(config, over, cloud, num_grasps, threads, frames, split, log)
    return rows


def _bench_cloud(config, overrides, cloud, num_grasps, threads, frames, split, log) -> list[BenchRow]:
    base = compose(config, overrides)
    split = split or (list(base.get("splits") or []) or [None])[0]
    if split is None:
        raise ConfigError(f"tz bench: {config} names no split; give --split")
    detectors = plugin_names(base, overrides, "detector")
    trackers = plugin_names(base, overrides, "tracker")
    if BASELINE not in trackers:
        trackers = [BASELINE] + trackers
    fr, truth, refs, data_ms = bench_frames(base, split, frames)
    points = len(fr[0].points)
    rows: list[BenchRow] = []
    for device in devices():
        for det_name in detectors:
            for m in num_grasps:
                for n in threads:
                    cfg = compose(config, overrides + [f"detector.name={det_name}", f"detector.num_grasps={m}"])
                    with thread_limits(n):
                        detector = build("detector", plugin_block(cfg, "detector", n, device))
                        dets, det_ms = _detect_all(detector, fr)
                        del detector
                        group: list[BenchRow] = []
                        for trk_name in trackers:
                            tcfg = compose(config, overrides + [f"tracker.name={trk_name}"])
                            tracker = build("tracker", plugin_block(tcfg, "tracker", n, device))
                            trk_ms, ev_ms = _track_all(tracker, fr, dets, truth, refs)
                            total = data_ms + det_ms + trk_ms + ev_ms
                            row = BenchRow(det_name, trk_name, m, n, len(fr), cloud, points, device, data_ms, det_ms,
                                           trk_ms, ev_ms, 1e3 / total)
                            group.append(row)
                            log(format_row(row))
                    base_row = next(r for r in group if r.tracker == BASELINE)
                    for r in group:
                        r.fps_vs_nearest = r.loop_fps / base_row.loop_fps
                        r.track_vs_nearest = r.track_ms / base_row.track_ms if base_row.track_ms > 0 else float("nan")
                    rows.extend(group)
    return rows


def format_row(r: BenchRow) -> str:
    """One log line of a row."""
    return (f"{r.detector} + {r.tracker}, M={r.num_grasps}, {r.threads} thread(s), {r.cloud} cloud ({r.points} points), "
            f"{r.device}: data {r.data_ms:.1f} / detect "
            f"{r.detect_ms:.1f} / track {r.track_ms:.1f} / evaluate {r.evaluate_ms:.1f} ms, {r.loop_fps:.1f} frames/s")


COLUMNS = ("cloud", "device", "detector", "tracker", "M", "threads", "data ms", "detect ms", "track ms", "evaluate ms",
           "loop fps",
           "fps / nearest", "track ms / nearest")


def table(rows: list[BenchRow]) -> str:
    """The rows as a markdown table, with the load average (the machine may be shared)."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for r in rows:
        cells = [f"{r.cloud} ({r.points // 1000} k)", r.device, r.detector, r.tracker, str(r.num_grasps), str(r.threads),
                 f"{r.data_ms:.1f}", f"{r.detect_ms:.1f}",
                 f"{r.track_ms:.1f}", f"{r.evaluate_ms:.1f}", f"{r.loop_fps:.1f}", f"{r.fps_vs_nearest:.2f}",
                 f"{r.track_vs_nearest:.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    lines.append("")
    lines.append(f"Medians over {rows[0].frames if rows else 0} frames; load average {load} on {os.cpu_count()} cores.")
    return "\n".join(lines)


def as_dicts(rows: list[BenchRow]) -> list[dict]:
    """JSON-ready rows."""
    return [dataclasses.asdict(r) for r in rows]
