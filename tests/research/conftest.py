"""The research scripts import each other by module name (``research/scripts/`` on the path), and share
the benchmark tests' fixtures (the gnn tests' tiny architecture, ``run_script``, ``synth_experiment``)."""

from __future__ import annotations

import sys

from benchmarks.conftest import run_script, synth_experiment, tiny  # noqa: F401  (the fixtures, shared)
from tracking_zoo.paths import project_root

sys.path.insert(0, str(project_root() / "research" / "scripts"))
