"""What the core does to every built detector's output: ``detector.min_score`` and rotations
repaired from round-off (``tracking_zoo.detector_output``, applied by ``config.build``)."""

from __future__ import annotations

import numpy as np
import pytest

import tracking_zoo as tz
from fakes import ScoredDetector, make_plugin_module
from tracking_zoo.config import build
from tracking_zoo.errors import ConfigError, InputError
from tracking_zoo.live.config import compose_live


@pytest.fixture
def scored(register_plugin):
    register_plugin(make_plugin_module("tests-scored", register_detectors=[ScoredDetector]))


def _detector(*overrides):
    return build("detector", compose_live(["detector.name=scored_detector", *overrides], kinds=("detector",)).detector)


def _frame():
    return tz.Frame(np.zeros((4, 3)), np.zeros((4, 3)), 0.0, np.eye(3), np.eye(4), (4, 4), 0)


def test_min_score_drops_low_grasps_with_their_features(scored):
    dets = _detector("detector.min_score=0.5").detect(_frame())
    np.testing.assert_allclose(dets.grasps.scores, [1.0, 0.8, 0.6])
    np.testing.assert_allclose(dets.seed_features[:, 0], [1.0, 0.8, 0.6])  # still aligned with the grasps
    assert dets.global_feature.shape == (4,)


def test_min_score_zero_keeps_all_and_is_the_core_default(scored):
    cfg = compose_live(["detector.name=scored_detector"], kinds=("detector",))
    assert cfg.detector.min_score == 0.0  # a third-party Config without the key gets it from the core
    assert len(build("detector", cfg.detector).detect(_frame()).grasps) == 6


@pytest.mark.parametrize("value", ["-0.1", "abc"])
def test_bad_min_score_names_the_key(scored, value):
    with pytest.raises(ConfigError, match=r"detector\.min_score"):
        compose_live(["detector.name=scored_detector", f"detector.min_score={value}"], kinds=("detector",))


def test_round_off_rotations_are_repaired_not_fatal(scored):
    with pytest.raises(InputError, match="not orthonormal"):  # the plugin on its own is refused ...
        ScoredDetector(ScoredDetector.Config(off=1.5e-4)).detect(_frame())
    dets = _detector("detector.off=1.5e-4").detect(_frame())  # ... built by the core, it is repaired
    R = dets.grasps.rotation_matrices
    assert np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max() < 1e-12
    np.testing.assert_allclose(R, np.repeat(np.eye(3)[None], 6, 0), atol=1e-12)  # the nearest rotation


def test_garbage_rotations_are_still_refused(scored):
    with pytest.raises(InputError, match="not orthonormal"):
        _detector("detector.off=0.05").detect(_frame())
