"""tz-example: the plugin's own check and the tracking-zoo contract suite on it."""

import os
import subprocess
import sys

import numpy as np

from tracking_zoo.interfaces import Detections
from tracking_zoo.testing.scene import box_frame, box_grasps

from tz_example import ExampleTracker


def test_follows_a_moving_target_and_loses_a_far_one():
    tracker = ExampleTracker()
    tracker.reset(box_frame(), Detections(box_grasps()), box_grasps())
    moved = box_grasps(np.array([0.01, 0.0, 0.0]))
    out = tracker.update(box_frame(index=1), Detections(moved))
    np.testing.assert_allclose(out.translations, moved.translations)
    far = box_grasps(np.array([0.2, 0.0, 0.0]))
    assert len(tracker.update(box_frame(index=2), Detections(far))) == 0


def test_contract_suite_passes():
    env = dict(os.environ, TRACKING_ZOO_PLUGINS="example")
    out = subprocess.run([sys.executable, "-m", "pytest", "-v", "-p", "no:cacheprovider", "--pyargs", "tracking_zoo.testing"],
                         capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "[tracker:example] PASSED" in out.stdout  # the suite found this plugin
