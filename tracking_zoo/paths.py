"""Where generated data, caches and runs live."""

from __future__ import annotations

import os
from pathlib import Path

DATA_ENV = "TRACKING_ZOO_DATA"


def data_root() -> Path:
    """``$TRACKING_ZOO_DATA`` or ``~/.cache/tracking-zoo``: generated data and caches."""
    value = os.environ.get(DATA_ENV)
    return Path(value).expanduser() if value else Path.home() / ".cache" / "tracking-zoo"


def project_root() -> Path:
    """The source checkout holding ``configs/`` (the folder above this package)."""
    return Path(__file__).resolve().parent.parent


def runs_root() -> Path:
    """``runs/`` under the current working directory."""
    return Path.cwd() / "runs"


def resolve_path(path: str | os.PathLike, base: str | os.PathLike | None = None) -> Path:
    """A path from a config or the command line as an absolute :class:`Path`.

    ``~`` is expanded; an absolute path is kept; a relative one is taken from ``base`` (default: the
    source checkout, :func:`project_root`, where ``checkpoints/`` and ``configs/`` live).
    """
    p = Path(path).expanduser()
    if p.is_absolute():
        return p
    return (Path(base) if base is not None else project_root()) / p
