"""``tz`` in a process of its own with the tests' fake plugins registered (``fake_synth``,
``fake_oracle``, ``fake_hold``), for tests that kill the process: python sweep_driver.py ARGS."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path[:0] = [str(Path(__file__).parent), str(Path(__file__).parents[1])]

from fakes import HoldTracker, make_plugin_module  # noqa: E402
from synthetic import FakePlugins  # noqa: E402

from tracking_zoo import registry  # noqa: E402
from tracking_zoo.cli import main  # noqa: E402

if __name__ == "__main__":
    registry.pm.register(FakePlugins(), name="tests-eval-fakes")
    registry.pm.register(make_plugin_module("tests-fakes", register_trackers=[HoldTracker]), name="tests-fakes")
    raise SystemExit(main(sys.argv[1:]))
