import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture
def synth_plugins():
    """Register the fake dataset and detector of ``synthetic.py`` for one test."""
    from synthetic import FakePlugins

    from tracking_zoo.registry import pm

    plugin = FakePlugins()
    pm.register(plugin, name="tests-eval-fakes")
    yield
    pm.unregister(plugin)
