"""A soak: thousands of frames through detector + tracker, watching memory and time per frame.

The frames of one sequence are played forwards, then backwards, then forwards
again (a ping-pong loop), so the motion stays continuous and the tracker is
reset only once, like a long live stream. The detector runs on every frame.
Every ``every`` frames a sample records the process's resident memory (RSS,
MB) and the window's median wall and CPU ms per frame. CPU time is the growth
measure: on a shared machine it moves much less with the other processes'
load than wall time does.
"""

from __future__ import annotations

import gc
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from ..config import build, compose
from .bench import bench_frames, plugin_block, thread_limits

#: Trackers a soak covers unless ``tracker.name=`` narrows it.
SOAK_TRACKERS = ("gnn", "pose6d")


@dataclass
class SoakSample:
    """One sample: frames done, RSS (MB), the window's median wall / CPU ms per frame."""

    frame: int
    rss_mb: float
    wall_ms: float
    cpu_ms: float


@dataclass
class SoakResult:
    """The samples of one detector + tracker soak."""

    detector: str
    tracker: str
    frames: int
    samples: list[SoakSample] = field(default_factory=list)

    def rss_growth_mb(self) -> float:
        """Largest RSS after the first sample (the warm-up) minus the first sample's."""
        rss = [s.rss_mb for s in self.samples]
        return max(rss[1:], default=rss[0]) - rss[0] if rss else float("nan")

    def cpu_growth(self) -> float:
        """Median CPU ms per frame of the later half of the windows over that of the earlier half
        (the first, warm-up window left out): 1 = no growth."""
        cpu = [s.cpu_ms for s in self.samples[1:]]
        if len(cpu) < 2:
            return float("nan")
        half = len(cpu) // 2
        return float(np.median(cpu[half:]) / np.median(cpu[:half]))

    def as_dict(self) -> dict:
        """JSON-ready form with the two summary figures."""
        return {**asdict(self), "rss_growth_mb": self.rss_growth_mb(), "cpu_growth": self.cpu_growth()}


def rss_mb() -> float:
    """This process's resident memory in MB."""
    import psutil

    return psutil.Process().memory_info().rss / 2**20


def ping_pong(n: int):
    """Frame indices 0, 1, .., n-1, n-2, .., 1, 0, 1, ... forever (n >= 2)."""
    period = 2 * (n - 1)
    i = 0
    while True:
        k = i % period
        yield k if k < n else period - k
        i += 1


def soak_pair(config: str, overrides: list[str], trk_name: str, count: int, every: int, frames, refs,
              threads: int = 1, log=print) -> SoakResult:
    """Run ``count`` frames through the experiment's detector + tracker ``trk_name``; a sample every ``every``."""
    cfg = compose(config, overrides + [f"tracker.name={trk_name}"])
    det_name = str(cfg.detector.name)
    with thread_limits(threads):
        detector = build("detector", plugin_block(cfg, "detector", threads))
        tracker = build("tracker", plugin_block(cfg, "tracker", threads))
        result = SoakResult(det_name, trk_name, count)
        order = ping_pong(len(frames))
        tracker.reset(frames[next(order)], detector.detect(frames[0]), refs)  # the order starts at frame 0
        wall, cpu = [], []
        for i in range(1, count + 1):
            f = frames[next(order)]
            t0, c0 = time.perf_counter(), time.process_time()
            tracker.update(f, detector.detect(f))
            wall.append((time.perf_counter() - t0) * 1e3)
            cpu.append((time.process_time() - c0) * 1e3)
            if i % every == 0 or i == count:
                gc.collect()
                s = SoakSample(i, rss_mb(), float(np.median(wall)), float(np.median(cpu)))
                result.samples.append(s)
                log(f"soak {det_name} + {trk_name}: {s.frame} frames, RSS {s.rss_mb:.0f} MB, "
                    f"{s.wall_ms:.1f} ms wall / {s.cpu_ms:.1f} ms CPU per frame")
                wall, cpu = [], []
    return result


def run_soak(config: str, overrides: list[str], count: int, every: int, split: str | None = None,
             threads: int = 1, log=print) -> list[SoakResult]:
    """Soak the experiment's detector with each soak tracker (or the one ``tracker.name=`` names)."""
    from .bench import plugin_names

    cfg = compose(config, overrides)
    split = split or list(cfg.splits)[0]
    frames, _, refs, _ = bench_frames(cfg, split, 10**6)
    named = [o.partition("=")[2].strip() for o in overrides if o.partition("=")[0].strip() == "tracker.name"]
    trackers = named or [t for t in SOAK_TRACKERS if t in plugin_names(cfg, [], "tracker")]
    return [soak_pair(config, overrides, t, count, every, frames, refs, threads, log) for t in trackers]


def soak_table(results: list[SoakResult]) -> str:
    """A markdown table: per pair, RSS at the first and last sample, growth, CPU ms per frame first / last."""
    lines = ["| detector + tracker | frames | RSS first / last MB | RSS growth MB | CPU ms/frame first / last | "
             "CPU growth | wall ms/frame last |", "|---|---|---|---|---|---|---|"]
    for r in results:
        a, b = r.samples[0], r.samples[-1]
        lines.append(f"| {r.detector} + {r.tracker} | {r.frames} | {a.rss_mb:.0f} / {b.rss_mb:.0f} | "
                     f"{r.rss_growth_mb():.1f} | {a.cpu_ms:.1f} / {b.cpu_ms:.1f} | {r.cpu_growth():.2f} | {b.wall_ms:.1f} |")
    return "\n".join(lines)
