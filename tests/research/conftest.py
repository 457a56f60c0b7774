"""The research scripts import each other by module name (``research/scripts/`` on the path), and use
the gnn tests' tiny architecture."""

from __future__ import annotations

import sys

from plugins.gnn.conftest import tiny  # noqa: F401  (the fixture, shared)
from tracking_zoo.paths import project_root

sys.path.insert(0, str(project_root() / "research" / "scripts"))
