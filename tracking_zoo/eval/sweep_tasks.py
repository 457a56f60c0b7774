"""The work a sweep hands out: one run of a (variant, split, seed), or filling one
detection cache. Both take and return plain data only (dicts, strings), so
they run the same in the sweep's own process and in a Ray worker.

A run writes its folder like ``tz run`` does (``config.yaml``, ``summary.json``
last, ...) plus ``fingerprint.json`` (first) and, when it raises,
``error.txt`` (the reason, then the traceback) instead of a summary. Every
start and end is appended to the sweep's ``events.log``
(``<time> start|done|failed <run> <fingerprint id>``), the record that shows
no finished run was ever started again.
"""

from __future__ import annotations

import json
import os
import shutil
import time
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ..timing import timed
from .fingerprint import FILE as FINGERPRINT

EVENTS = "events.log"
ERROR = "error.txt"
SUMMARY = "summary.json"


def is_complete(folder: Path, fid: str) -> bool:
    """Whether a run folder holds a summary.json written for fingerprint ``fid``."""
    folder = Path(folder)
    if not (folder / SUMMARY).is_file() or not (folder / FINGERPRINT).is_file():
        return False
    try:
        return json.loads((folder / FINGERPRINT).read_text()).get("id") == fid
    except (OSError, ValueError):
        return False


def log_event(sweep_folder: Path, event: str, name: str, fid: str) -> None:
    """Append one line to the sweep's ``events.log`` (one write call: lines do not interleave)."""
    line = f"{time.strftime('%Y-%m-%d %H:%M:%S')} {event} {name} {fid} pid={os.getpid()}\n"
    fd = os.open(Path(sweep_folder) / EVENTS, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line.encode())
    finally:
        os.close(fd)


def logged(sweep_folder: Path, event: str) -> set[tuple[str, str]]:
    """The (run name, fingerprint id) pairs with an ``event`` line in the sweep's ``events.log``
    (the format ``log_event`` writes); empty when there is no log yet."""
    path = Path(sweep_folder) / EVENTS
    lines = path.read_text().splitlines() if path.is_file() else []
    return {(w[3], w[4]) for w in (line.split() for line in lines) if len(w) >= 5 and w[2] == event}


def failure_reason(exc: BaseException) -> str:
    """One line naming an exception: ``Type: first line of its message``."""
    msg = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {msg[0]}" if msg else type(exc).__name__


def write_error(folder: Path, reason: str, detail: str = "") -> None:
    """``error.txt`` in a run folder: the reason, a blank line, then the detail (a traceback)."""
    from ..atomic import atomic_write_text

    atomic_write_text(Path(folder) / ERROR, f"failed: {reason}\n\n{detail}".rstrip() + "\n")


def _setup(env: dict[str, str], cwd: str) -> None:
    os.environ.update(env)
    if cwd and Path(cwd).is_dir():
        os.chdir(cwd)


def run_unit(config: dict, folder: str, fid: str, name: str, sweep_folder: str,
             env: dict[str, str] | None = None, cwd: str = "") -> dict[str, Any]:
    """Run one experiment (a plain resolved config) into ``folder``.

    Takes the config, the run folder, its fingerprint id and display name, the sweep
    folder (for ``events.log``), environment variables to set and the working folder
    to run in. Returns ``{"name", "status": "ok" | "failed", "reason"}``; a run that
    raises leaves ``error.txt`` and no summary; one already complete for ``fid`` is left as it is.
    """
    _setup(env or {}, cwd)
    path = Path(folder)
    with run_lock(path):
        if is_complete(path, fid):  # finished by a worker of an earlier, killed sweep process
            return {"name": name, "status": "ok", "reason": ""}
        return _run_locked(config, path, fid, name, Path(sweep_folder))


@contextmanager
def run_lock(folder: Path) -> Iterator[None]:
    """An exclusive lock on a run (``.<run>.lock`` beside its folder), held while it runs.

    A sweep process killed with ``kill -9`` may leave a Ray worker finishing its run for a
    moment; the resumed sweep's run of the same folder waits for it instead of racing it.
    """
    import fcntl

    folder.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder.parent / f".{folder.name}.lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _run_locked(config: dict, path: Path, fid: str, name: str, sweep_folder: Path) -> dict[str, Any]:
    from omegaconf import OmegaConf

    from ..atomic import atomic_write_text
    from ..experiment import execute
    from ..runs import RunDir

    if path.exists():
        shutil.rmtree(path)  # an interrupted or failed run starts again from nothing
    run_dir = RunDir(path)
    atomic_write_text(path / FINGERPRINT, json.dumps({"id": fid, "run": name}) + "\n")
    log_event(sweep_folder, "start", name, fid)
    try:
        cfg = OmegaConf.create(config)
        OmegaConf.set_struct(cfg, True)
        execute(cfg, run_dir)
    except Exception as exc:  # isolated: the sweep goes on and reports it
        reason = failure_reason(exc)
        write_error(path, reason, traceback.format_exc())
        log_event(sweep_folder, "failed", name, fid)
        return {"name": name, "status": "failed", "reason": reason}
    log_event(sweep_folder, "done", name, fid)
    return {"name": name, "status": "ok", "reason": ""}


def detection_jobs(runs: list) -> list[tuple[dict, str]]:
    """(config, split) of one run per distinct detection cache the runs (sweep runs) read."""
    from omegaconf import OmegaConf

    from .detection_cache import cache_key
    from .runner import eval_settings

    jobs: dict[str, tuple[dict, str]] = {}
    for r in runs:
        if not r.split or not eval_settings(OmegaConf.create(r.config)).detection_cache:
            continue
        key = cache_key(r.config["detector"], r.config["dataset"], r.split, r.doc["data"].get(r.split, ""))
        jobs.setdefault(key, (r.config, r.split))
    return list(jobs.values())


def fill_detections(config: dict, split: str, env: dict[str, str] | None = None, cwd: str = "") -> dict[str, Any]:
    """Detect every frame of ``split`` that the config's detection cache lacks and store it.

    Timed like the runner times detection (one untimed first call, then per frame), so
    runs reading the cache report the detector's real cost. Returns
    ``{"split", "computed": sequences detected now, "status", "reason"}``; errors are
    reported, not raised (the runs that need the detections then fail with them).
    """
    from omegaconf import OmegaConf

    from ..config import build
    from ..experiment import seed_everything
    from .detection_cache import DetectionCache

    _setup(env or {}, cwd)
    try:
        cfg = OmegaConf.create(config)
        seed_everything(int(cfg.seed))
        dataset = build("dataset", cfg.dataset)
        data_dir = dataset.prepare(split)
        cache = DetectionCache.for_split(cfg.detector, cfg.dataset, split, data_dir)
        detector, computed = None, 0
        for seq in dataset.sequences(split):
            if cache.load(seq.name, seq.num_frames) is not None:
                continue
            dets, ms = [], []
            for frame in seq.frames():
                if detector is None:
                    detector = build("detector", cfg.detector)
                    detector.detect(frame)  # untimed: first-call costs are not per frame
                d, t = timed(detector.detect, frame)
                dets.append(d)
                ms.append(t)
            cache.save(seq.name, dets, ms)
            computed += 1
    except Exception as exc:
        return {"split": split, "computed": 0, "status": "failed", "reason": failure_reason(exc)}
    return {"split": split, "computed": computed, "status": "ok", "reason": ""}
