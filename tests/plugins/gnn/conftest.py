"""Shared fixtures of the gnn tests: a tiny architecture and one synthetic window."""

from __future__ import annotations

import numpy as np
import pytest

from tz_gnn.settings import ModelConfig


def tiny_model() -> ModelConfig:
    """An architecture small enough for fast tests."""
    return ModelConfig(part_dim=16, model_dim=32, rounds=1, heads=4, crop_samples=8, encoder_points=256,
                       crop_points=512, temporal_dim=32, temporal_layers=1, temporal_heads=4, window=4)


def window_of():
    """Four rendered frames of one random scene (tz_gnn.synth), 64 grasps each."""
    from tz_gnn.synth import WindowGenerator

    return WindowGenerator(4, 64).window(np.random.default_rng(7))


@pytest.fixture
def tiny() -> ModelConfig:
    """An architecture small enough for fast tests."""
    return tiny_model()


@pytest.fixture(scope="session")
def window():
    """Four rendered frames of one random scene (tz_gnn.synth), 64 grasps each."""
    return window_of()


@pytest.fixture(scope="session")
def graspnet_detections(window):
    """graspnet's detections (256 grasps, with seed features) of the window's frames."""
    from omegaconf import OmegaConf

    from tracking_zoo.config import build

    frames, _ = as_frames(window)
    det = build("detector", OmegaConf.create({"name": "graspnet", "num_grasps": 256}))
    return [det.detect(f) for f in frames]


@pytest.fixture(scope="session")
def contact_graspnet_detections(window):
    """contact_graspnet's detections (256 grasps, with its 128-d point features) of the window's frames."""
    from omegaconf import OmegaConf

    from tracking_zoo.config import build

    frames, _ = as_frames(window)
    det = build("detector", OmegaConf.create({"name": "contact_graspnet", "num_grasps": 256, "device": "cpu"}))
    return [det.detect(f) for f in frames]


def as_frames(window):
    """SynthFrames -> (Frames, Detections) as a tracker sees them (no ground truth)."""
    from tz_gnn.synth import FOCAL, IMAGE_H, IMAGE_W

    from tracking_zoo import Detections, Frame, GraspGroup

    K = np.array([[FOCAL, 0, IMAGE_W / 2], [0, FOCAL, IMAGE_H / 2], [0, 0, 1.0]])
    frames = [Frame(f.points, f.colors, float(i), K, f.camera_pose, (IMAGE_W, IMAGE_H), i) for i, f in enumerate(window)]
    dets = [Detections(GraspGroup.from_parts(f.grasp_R, f.grasp_t, scores=0.5)) for f in window]
    return frames, dets


def box_with_decoys(step: float, decoy, num_frames: int = 6):
    """A box sliding ``step`` m a frame (tracking_zoo.testing.scene) and, per frame, detections: its 5
    grasps where it is, then 5 decoys moved by ``decoy`` (3,) m."""
    from tracking_zoo import Detections, GraspGroup
    from tracking_zoo.testing.scene import box_grasps, box_sequence

    seq = box_sequence("box", "test", num_frames=num_frames, step_m=step)
    dets = []
    for j in range(seq.num_frames):
        shift = np.array([step * j, 0.0, 0.0])
        g = GraspGroup.concat([box_grasps(shift, count=5), box_grasps(shift + np.asarray(decoy), count=5)])
        dets.append(Detections(g.with_columns(scores=0.5, track_ids=-1)))
    return seq, dets
