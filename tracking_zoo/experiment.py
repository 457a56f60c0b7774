"""One experiment: write the run folder's header files, then dispatch on ``cfg.mode``."""

from __future__ import annotations

import random
from typing import Any

import numpy as np
from omegaconf import DictConfig

from .errors import ConfigError
from .runs import RunDir


def seed_everything(seed: int) -> None:
    """Seed Python, numpy and (when imported) torch."""
    import sys

    random.seed(seed)
    np.random.seed(seed)
    if "torch" in sys.modules:
        sys.modules["torch"].manual_seed(seed)


def execute(cfg: DictConfig, run_dir: RunDir) -> dict[str, Any]:
    """Run one composed experiment into ``run_dir``; returns the summary (also in summary.json)."""
    run_dir.write_config(cfg)
    run_dir.write_plugins()
    run_dir.log(f"experiment {cfg.experiment} mode {cfg.mode} seed {cfg.seed}")
    seed_everything(int(cfg.seed))
    if cfg.mode == "tracking":
        from .eval.runner import run_tracking

        summary = run_tracking(cfg, run_dir)
    elif cfg.mode == "detector_eval":
        from .objects.detector_eval import run_detector_eval

        summary = run_detector_eval(cfg, run_dir)
    elif cfg.mode == "executor":
        from .eval.executor_runner import run_executor

        summary = run_executor(cfg, run_dir)
    else:  # validate() already refuses other modes
        raise ConfigError(f"unknown mode '{cfg.mode}'")
    run_dir.log("done")
    return summary
