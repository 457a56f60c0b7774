"""Fault injection for sweeps: kill -9 a ``tz sweep`` process at random points, resume it, and
check what the resume left (shared by the local and the Ray backend's tests)."""

from __future__ import annotations

import csv
import json
import math
import os
import random
import signal
import subprocess
import time
from collections import Counter
from pathlib import Path

TIMING = {"detector_ms_per_frame", "tracker_ms_per_frame"}


def table(folder: Path) -> list[dict]:
    """table.csv rows without the timing columns."""
    with open(folder / "table.csv", newline="") as fh:
        return [{k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(fh)]


def tables_agree(a: list[dict], b: list[dict], rel: float = 1e-9) -> bool:
    """The same rows, text fields equal and numbers within ``rel`` of each other: Ray's workers run
    their BLAS on one thread each (Ray sets OMP_NUM_THREADS), so sums may differ in the last digits."""

    def same(x: str, y: str) -> bool:
        try:
            return math.isclose(float(x), float(y), rel_tol=rel, abs_tol=1e-12)
        except ValueError:
            return x == y

    return len(a) == len(b) and all(r.keys() == q.keys() and all(same(r[k], q[k]) for k in r) for r, q in zip(a, b))


def run(cmd: list[str], cwd: Path, env: dict) -> int:
    """Run ``cmd`` to the end; returns its exit status."""
    return subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, timeout=600).returncode


def _events(runs_dir: Path, before: set) -> int:
    new = set(runs_dir.iterdir()) - before if runs_dir.is_dir() else set()
    log = next(iter(new)) / "events.log" if new else None
    return log.read_text().count("\n") if log is not None and log.is_file() else 0


def run_killed(cmd: list[str], runs_dir: Path, cwd: Path, env: dict, after_events: int, delay: float) -> tuple[bool, int]:
    """Start ``cmd`` and SIGKILL it (its whole process group) ``delay`` s after its sweep's events.log
    holds ``after_events`` lines. Returns (whether it was killed rather than finished, lines at the kill)."""
    before = set(runs_dir.iterdir()) if runs_dir.is_dir() else set()
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    while proc.poll() is None and _events(runs_dir, before) < after_events:
        time.sleep(0.02)
    time.sleep(delay)
    if proc.poll() is not None:
        return False, _events(runs_dir, before)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    return True, _events(runs_dir, before)


def reference_run(cmd: list[str], runs_dir: Path, cwd: Path, env: dict) -> tuple[Path, float]:
    """Run the sweep uninterrupted; returns (its folder, seconds from its start to its first event)."""
    before = set(runs_dir.iterdir()) if runs_dir.is_dir() else set()
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    first = None
    while proc.poll() is None:
        if first is None and _events(runs_dir, before):
            first = time.perf_counter() - t0
        time.sleep(0.05)
    assert proc.returncode == 0, proc.stderr.read().decode()[-2000:]
    (folder,) = set(runs_dir.iterdir()) - before
    return folder, first if first is not None else time.perf_counter() - t0


def check_complete(folder: Path) -> None:
    """Every planned run has its summary for its fingerprint id, and none ran after it finished."""
    runs = json.loads((folder / "sweep.json").read_text())["runs"]
    for name, r in runs.items():
        part = folder / name.split("/")[0] / "parts" / name.split("/")[1]
        assert (part / "summary.json").is_file(), name
        assert json.loads((part / "fingerprint.json").read_text())["id"] == r["id"], name
    lines = [line.split() for line in (folder / "events.log").read_text().splitlines()]
    done = Counter(w[3] for w in lines if w[2] == "done")
    assert set(done) == set(runs) and max(done.values()) == 1, done  # each finished exactly once
    finished: set[str] = set()
    for w in lines:
        assert not (w[2] == "start" and w[3] in finished), f"{w[3]} started again after it finished"
        if w[2] == "done":
            finished.add(w[3])


def kill_and_resume(cmd: list[str], runs_dir: Path, cwd: Path, env: dict, trials: int, seed: int = 0) -> list[str]:
    """Run the sweep once uninterrupted (the reference), then ``trials`` times: start it, SIGKILL it at
    a random point (after a random number of its events, then a random delay; or before its first run),
    resume it to the end, and check every run complete, none run twice, and the table equal to the
    reference's but for timings. Returns a line per trial: where it was killed."""
    ref_folder, to_first = reference_run(cmd, runs_dir, cwd, env)
    check_complete(ref_folder)
    reference = table(ref_folder)
    n_events = (ref_folder / "events.log").read_text().count("\n")
    rng = random.Random(seed)
    report = []
    for _ in range(trials):
        k = rng.randrange(n_events)
        delay = rng.uniform(0.0, to_first) if k == 0 else rng.uniform(0.0, 0.5)
        before = set(runs_dir.iterdir())
        killed, lines = run_killed(cmd, runs_dir, cwd, env, k, delay)
        new = set(runs_dir.iterdir()) - before
        report.append(f"after {k} events + {delay:.2f} s: {'killed' if killed else 'finished'} at {lines} events")
        if not new:  # killed before its folder existed: nothing to resume
            continue
        (folder,) = new
        assert run(cmd + ["--resume", str(folder)], cwd, env) == 0
        check_complete(folder)
        assert table(folder) == reference
    return report
