"""LiveTracker: the detect + track loop a camera driver calls frame by frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

import tracking_zoo as tz
from tracking_zoo.errors import ConfigError, DataError, InputError
from tracking_zoo.geometry import invert_pose, transform_points
from tracking_zoo.live import LiveTracker
from tracking_zoo.objects.render import look_at

CAMERA = look_at(np.array([0.05, -0.45, 0.55]), np.zeros(3))


def _scene(shift=(0.0, 0.0)):
    """Camera-frame cloud of a table with a box on it, the box moved by ``shift`` (m, world x y)."""
    rng = np.random.default_rng(0)
    table = np.c_[rng.uniform(-0.3, 0.3, (3000, 2)), np.zeros(3000)]
    box = np.concatenate([
        np.c_[rng.uniform(-0.025, 0.025, (600, 2)), np.full(600, 0.08)],
        np.c_[np.full(300, -0.025), rng.uniform(-0.025, 0.025, 300), rng.uniform(0, 0.08, 300)],
        np.c_[rng.uniform(-0.025, 0.025, 300), np.full(300, -0.025), rng.uniform(0, 0.08, 300)],
    ]) + [shift[0], shift[1], 0.0]
    return transform_points(invert_pose(CAMERA), np.concatenate([table, box])).astype(np.float32)


class _Counting(tz.Detector):
    """Counts its calls; one fixed grasp per frame."""

    name = "counting"

    @dataclass
    class Config:
        num_grasps: int = 1

    calls = 0

    def detect(self, frame):
        self.calls += 1
        return tz.Detections(tz.GraspGroup.from_parts(np.eye(3)[None], frame.points[:1]))


class _Recording(tz.Tracker):
    """Records what it is given; echoes the targets."""

    name = "recording"

    @dataclass
    class Config:
        pass

    def __init__(self, cfg=None):
        super().__init__(cfg)
        self.resets, self.frames = 0, []

    def reset(self, frame, detections, targets):
        self.resets += 1
        self.targets = targets

    def update(self, frame, detections):
        self.frames.append(frame)
        return self.targets


def _targets(n=2):
    return tz.GraspGroup.from_parts(np.repeat(np.eye(3)[None], n, 0), np.zeros((n, 3)) + [0, 0, 0.8])


def test_loop_warms_up_times_and_keeps_the_fitted_camera():
    det, trk = _Counting(), _Recording()
    live = LiveTracker(det, trk)
    first = live.start(_scene(), _targets())
    assert (det.calls, trk.resets) == (2, 2)  # one untimed warm-up call each, as tz run does
    assert [f.index for f in trk.frames] == [0]  # and an untimed update on the first frame
    assert first.grasps.track_ids.tolist() == [0, 1]  # targets without ids get 0..K-1
    steps = [live.step(_scene((0.01 * j, 0.0)), timestamp=0.1 * j) for j in (1, 2)]
    assert det.calls == 4 and [f.index for f in trk.frames] == [0, 1, 2]
    assert [s.frame.timestamp for s in steps] == [0.1, 0.2]
    for s in [first, *steps]:
        assert s.detector_ms > 0 and s.tracker_ms > 0 and s.latency_ms == s.detector_ms + s.tracker_ms
        np.testing.assert_array_equal(s.frame.camera_pose, first.frame.camera_pose)  # fitted once, kept
    assert abs(first.frame.camera_pose[2, 3] - CAMERA[2, 3]) < 5e-3


def test_no_warmup_and_misuse():
    det, trk = _Counting(), _Recording()
    live = LiveTracker(det, trk, warmup=False)
    with pytest.raises(InputError, match="before start"):
        live.step(_scene())
    with pytest.raises(InputError, match="non-empty GraspGroup"):
        live.start(_scene(), tz.GraspGroup.empty())
    with pytest.raises(DataError, match="frame 0: .*millimetres"):
        live.start(_scene() * 1000, _targets())
    live.start(_scene(), _targets().with_columns(track_ids=np.array([4, 9])))
    assert (det.calls, trk.resets) == (1, 1)
    assert live.step(_scene()).grasps.track_ids.tolist() == [4, 9]


def test_real_detector_and_tracker_follow_a_moving_box():
    live = LiveTracker.from_config(["tracker.name=nearest", "detector.num_grasps=200"])
    assert (live.detector.name, live.tracker.name) == ("antipodal", "nearest")
    first = live.start(_scene(), _targets())  # placeholder targets replaced below
    target = first.detections.grasps[0].with_columns(track_ids=np.array([0]))
    live.start(_scene(), target)
    step = live.step(_scene((0.01, 0.0)))
    assert step.grasps.track_ids.tolist() == [0]
    moved = transform_points(CAMERA, step.grasps.translations) - transform_points(CAMERA, target.translations)
    assert np.linalg.norm(moved[0] - [0.01, 0.0, 0.0]) < 0.006  # followed the box's 1 cm


def test_from_config_refuses_a_misspelt_key():
    with pytest.raises(ConfigError, match="max_extnt.*Did you mean 'max_extent'"):
        LiveTracker.from_config(["max_extnt=3"])
    with pytest.raises(ConfigError, match="tracker 'nearest' has no option 'max_cst'"):
        LiveTracker.from_config(["tracker.name=nearest", "tracker.max_cst=2"])
