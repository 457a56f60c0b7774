"""The shipped checkpoint: loads, verifies, and returns M grasps with aligned features."""

from __future__ import annotations

import json

import numpy as np
import pytest

import tracking_zoo as tz
from tracking_zoo.errors import CheckpointError, ConfigError
from tracking_zoo.paths import project_root
from tz_graspnet import DEFAULT_CHECKPOINT, Config, GraspNetDetector


def _frame(seed: int = 0) -> tz.Frame:
    rng = np.random.default_rng(seed)
    table = np.c_[rng.uniform(-0.25, 0.25, (6000, 2)), 0.6 + rng.normal(0, 0.001, 6000)]
    box = rng.uniform([-0.03, -0.02, 0.53], [0.03, 0.02, 0.6], (3000, 3))
    pts = np.concatenate([table, box]).astype(np.float32)
    return tz.Frame(pts, np.full_like(pts, 0.5), 0.0, np.eye(3), np.eye(4))


def test_shipped_checkpoint_has_manifest_and_size_limit() -> None:
    path = project_root() / DEFAULT_CHECKPOINT
    assert path.is_file(), f"shipped checkpoint missing: {path}"
    assert path.stat().st_size <= 25 * 1024 * 1024
    m = json.loads((path.parent / "manifest.json").read_text())
    for key in ("training_config", "data_format_version", "git_commit", "steps", "wall_time_s", "final_losses", "val", "sha256"):
        assert key in m, key


@pytest.mark.parametrize("m", [256, 1024])
def test_detect_returns_m_grasps_with_features(m: int) -> None:
    det = GraspNetDetector(Config(num_grasps=m, num_points=4000, sa1_npoint=1024))
    d = det.detect(_frame())
    assert len(d.grasps) == m
    assert d.seed_features.shape == (m, 256) and d.seed_features.dtype == np.float32
    assert d.global_feature.shape == (256,)
    assert np.all(np.diff(d.grasps.scores) <= 1e-12)  # best first
    assert np.all(d.grasps.widths >= 0) and np.all(d.grasps.widths <= 0.1)
    assert set(np.round(d.grasps.depths, 3)) <= {0.01, 0.02, 0.03, 0.04}
    # grasp centres are points of the cloud (the seeds)
    pts = _frame().points
    dist = np.min(np.linalg.norm(d.grasps.translations[:50, None] - pts[None], axis=-1), axis=1)
    assert dist.max() < 1e-5
    # deterministic for a fixed seed
    again = det.detect(_frame())
    np.testing.assert_array_equal(again.grasps.array, d.grasps.array)


def test_drop_rejected_and_bad_configs(tmp_path) -> None:
    det = GraspNetDetector(Config(num_grasps=256, num_points=4000, sa1_npoint=512, drop_rejected=True))
    d = det.detect(_frame())
    assert len(d.grasps) <= 256 and np.all(d.grasps.scores > -1) and len(d.seed_features) == len(d.grasps)
    with pytest.raises(ConfigError, match="num_points"):
        GraspNetDetector(Config(num_grasps=2048, num_points=1000))
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"x")
    with pytest.raises(CheckpointError):
        GraspNetDetector(Config(checkpoint=str(bad)))


def test_device_auto_runs_and_a_bad_device_is_named() -> None:
    import torch

    det = GraspNetDetector(Config(num_grasps=64, num_points=2000, sa1_npoint=256, device="auto"))
    assert det.device.type == ("cuda" if torch.cuda.is_available() else "cpu")
    assert len(det.detect(_frame()).grasps) == 64
    with pytest.raises(ConfigError, match="detector.device"):
        GraspNetDetector(Config(num_grasps=64, device="gpu"))
