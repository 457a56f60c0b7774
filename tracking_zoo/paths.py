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
