"""Run folders: ``runs/<experiment>/<YYYYmmdd-HHMMSS>[-N]/``.

Every file is written to a temporary name and renamed into place, and
``summary.json`` is written last, so an interrupted run never leaves a
folder that looks complete.
"""

from __future__ import annotations

import csv
import io
import json
import subprocess
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from . import registry
from .atomic import atomic_write_text
from .paths import project_root, runs_root

SUMMARY = "summary.json"


def _jsonable(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return obj


def git_commit() -> str:
    """The project's git commit (with ``-dirty`` when the tree has changes), or "unknown"."""
    root = project_root()
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10)
        if sha.returncode != 0:
            return "unknown"
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=root, capture_output=True, text=True, timeout=10)
        return sha.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


class RunDir:
    """One run's output folder; see the module docstring for the layout."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)

    @classmethod
    def create(cls, experiment: str, path: Path | None = None, root: Path | None = None) -> RunDir:
        """A fresh folder ``<root>/<experiment>/<stamp>[-N]`` (root defaults to ./runs), or ``path``."""
        if path is not None:
            return cls(Path(path))
        base = (root or runs_root()) / experiment
        stamp = time.strftime("%Y%m%d-%H%M%S")
        base.mkdir(parents=True, exist_ok=True)
        for n in range(1000):
            candidate = base / (stamp if n == 0 else f"{stamp}-{n}")
            try:
                candidate.mkdir()
            except FileExistsError:
                continue
            return cls(candidate)
        raise RuntimeError(f"cannot create a run folder under {base}")

    @property
    def recording_path(self) -> Path:
        """``recording.rrd`` in this folder."""
        return self.path / "recording.rrd"

    def is_complete(self) -> bool:
        """Whether ``summary.json`` exists (it is written last)."""
        return (self.path / SUMMARY).is_file()

    def write_text(self, name: str, text: str) -> Path:
        """Atomically write a text file; returns its path."""
        atomic_write_text(self.path / name, text)
        return self.path / name

    def write_json(self, name: str, obj: Any) -> Path:
        """Atomically write ``obj`` as indented JSON."""
        return self.write_text(name, json.dumps(_jsonable(obj), indent=2) + "\n")

    def write_csv(self, name: str, rows: Sequence[Mapping[str, Any]], columns: Sequence[str] | None = None) -> Path:
        """Atomically write rows as CSV (columns from the first row unless given)."""
        columns = list(columns or (rows[0].keys() if rows else []))
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
        writer.writeheader()
        for row in rows:
            writer.writerow(_jsonable(dict(row)))
        return self.write_text(name, buf.getvalue())

    def write_config(self, cfg: DictConfig) -> Path:
        """``config.yaml``: the fully resolved config."""
        return self.write_text("config.yaml", OmegaConf.to_yaml(cfg, resolve=True))

    def write_plugins(self) -> Path:
        """``plugins.json``: every plugin with distribution and version, and the project's commit."""
        doc = registry.describe()
        doc["tracking_zoo_commit"] = git_commit()
        return self.write_json("plugins.json", doc)

    def write_summary(self, summary: Mapping[str, Any]) -> Path:
        """``summary.json``, atomically; call it last."""
        return self.write_json(SUMMARY, summary)

    def log(self, message: str) -> None:
        """Append a time-stamped line to ``log.txt``."""
        with open(self.path / "log.txt", "a", encoding="utf-8") as fh:
            fh.write(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {message}\n")
