"""Fault injection for sweeps: kill -9 a ``tz sweep`` process at random points, resume it, and
check what the resume left (shared by the local and the Ray backend's tests)."""

from __future__ import annotations

import csv
import json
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


def run(cmd: list[str], cwd: Path, env: dict, kill_after: float | None = None) -> int | None:
    """Run ``cmd``; with ``kill_after``, SIGKILL it (and its children) after that many seconds.
    Returns the exit status (None when it was killed)."""
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        proc.wait(timeout=kill_after if kill_after is not None else 300)
    except subprocess.TimeoutExpired:
        if kill_after is None:
            raise
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        return None
    return proc.returncode


def reference_run(cmd: list[str], runs_dir: Path, cwd: Path, env: dict) -> tuple[Path, float, float]:
    """Run the sweep uninterrupted; returns (its folder, seconds until the folder appeared, seconds in all)."""
    before = set(runs_dir.iterdir()) if runs_dir.is_dir() else set()
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    appeared = None
    while proc.poll() is None:
        if appeared is None and runs_dir.is_dir() and set(runs_dir.iterdir()) - before:
            appeared = time.perf_counter() - t0
        time.sleep(0.05)
    total = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr.read().decode()[-2000:]
    (folder,) = set(runs_dir.iterdir()) - before
    return folder, appeared or 0.0, total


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
    a random time between its folder's creation and the reference's end, resume it to the end, and
    check every run complete, none run twice, and the table equal to the reference's but for timings.
    Returns, per trial, the kill time and the events logged before the kill."""
    ref_folder, start, total = reference_run(cmd, runs_dir, cwd, env)
    check_complete(ref_folder)
    reference = table(ref_folder)
    rng = random.Random(seed)
    report = []
    for _ in range(trials):
        before = set(runs_dir.iterdir())
        t = rng.uniform(start, total)
        rc = run(cmd, cwd, env, kill_after=t)
        (folder,) = set(runs_dir.iterdir()) - before
        logged = (folder / "events.log").read_text().count("\n") if (folder / "events.log").is_file() else 0
        report.append(f"{t:.2f}s: {'finished' if rc == 0 else 'killed'} after {logged} events")
        assert run(cmd + ["--resume", str(folder)], cwd, env) == 0
        check_complete(folder)
        assert table(folder) == reference
    return report
