"""Hostile inputs through every registered detector and tracker (parametrised over the registry).

Each case must end in a clear :class:`InputError` or a defined output (valid
detections; for a tracker, a subset of the targets, a lost target being absent),
never another exception or a hang (a timeout per test). An empty or non-finite
cloud must be refused. A new plugin gets these
tests by registering.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from eval.synthetic import make_sequence

import tracking_zoo as tz
from tracking_zoo import registry
from tracking_zoo.errors import InputError
from tracking_zoo.frames import NO_COLOUR, Frame

TIMEOUT = 180  # s per test: generous for a shared 2-core machine, far below a hang
M = 64  # detections asked of each detector: small clouds, small M

DETECTORS = sorted(registry.available("detector"))
TRACKERS = sorted(registry.available("tracker"))


@pytest.fixture(scope="module")
def scene():
    """A small real scene: two objects on a table, a few frames, the references and their truth."""
    seq = make_sequence(num_frames=3, num_objects=2, grasps_per_object=2, seed=1)
    return seq, list(seq.frames()), seq.truth()


def _frame_like(frame: Frame, points: np.ndarray, colors: np.ndarray | None) -> Frame:
    return Frame(points, colors, frame.timestamp, frame.intrinsics, frame.camera_pose, frame.image_size, frame.index)


def hostile_frames(frame: Frame, table_mask: np.ndarray) -> dict[str, object]:
    """Name -> a callable building the hostile frame (building may itself raise InputError)."""
    pts, cols = frame.points, frame.colors
    nan = pts.copy()
    nan[::7] = np.nan
    inf = pts.copy()
    inf[3, 1] = np.inf
    return {
        "empty": lambda: _frame_like(frame, np.zeros((0, 3), np.float32), np.zeros((0, 3), np.float32)),
        "one_point": lambda: _frame_like(frame, pts[:1], cols[:1]),
        "same_point": lambda: _frame_like(frame, np.repeat(pts[:1], 500, 0), np.repeat(cols[:1], 500, 0)),
        "nan_points": lambda: _frame_like(frame, nan, cols),
        "inf_points": lambda: _frame_like(frame, inf, cols),
        "only_table": lambda: _frame_like(frame, pts[table_mask], cols[table_mask]),
        "no_colours": lambda: _frame_like(frame, pts, None),
    }


CASES = ("empty", "one_point", "same_point", "nan_points", "inf_points", "only_table", "no_colours")


def _build(kind: str, name: str):
    cls = registry.get(kind, name)
    cfg = cls.Config()
    if kind == "detector" and any(f.name == "num_grasps" for f in dataclasses.fields(cfg)):
        cfg = dataclasses.replace(cfg, num_grasps=M)
    return cls(cfg)


def _check_detections(det, limit: int) -> None:
    assert isinstance(det, tz.Detections)
    assert isinstance(det.grasps, tz.GraspGroup)
    assert len(det.grasps) <= limit
    assert np.all(np.diff(det.grasps.scores) <= 0), "detections must be sorted best first"


def _check_tracked(out, targets: tz.GraspGroup) -> None:
    assert isinstance(out, tz.GraspGroup)
    ids = out.track_ids.tolist()
    assert len(set(ids)) == len(ids), f"duplicate track ids {ids}"
    assert set(ids) <= set(targets.track_ids.tolist()), f"unknown track ids {ids}"


@pytest.fixture(scope="module")
def detectors():
    cache: dict[str, object] = {}

    def get(name):
        if name not in cache:
            cache[name] = _build("detector", name)
        return cache[name]

    return get


@pytest.mark.timeout(TIMEOUT)
@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("name", DETECTORS)
def test_detector_survives_hostile_frame(name, case, scene, detectors):
    _, frames, truth = scene
    make = hostile_frames(frames[0], truth.frames[0].point_object_ids == 0)[case]
    try:
        frame = make()
        det = detectors(name).detect(frame)
    except InputError as exc:  # a clear refusal is allowed for any hostile frame (a detector's minimum cloud, ...)
        assert str(exc), "an InputError must say what is wrong"
        return
    assert case not in ("empty", "nan_points", "inf_points"), f"{case} must be refused with an InputError"
    _check_detections(det, M)


def _detections(targets: tz.GraspGroup, kind: str) -> tz.Detections:
    if kind == "zero":
        return tz.Detections(tz.GraspGroup.empty())
    moved = targets.with_columns(track_ids=-1, object_ids=-1, scores=0.9)
    if kind == "duplicated":
        return tz.Detections(tz.GraspGroup.concat([moved, moved, moved]))
    return tz.Detections(moved)


def _track(name: str, scene, targets: tz.GraspGroup, detections: str) -> None:
    """Reset on frame 0 with ``targets``, update on frames 1 and 2; check each answer."""
    seq, frames, truth = scene
    tracker = _build("tracker", name)
    tracker.reset(frames[0], _detections(seq.references, detections), targets)
    for j in (1, 2):
        _check_tracked(tracker.update(frames[j], _detections(truth.frames[j].targets, detections)), targets)


@pytest.mark.timeout(TIMEOUT)
@pytest.mark.parametrize("detections", ["zero", "duplicated"])
@pytest.mark.parametrize("name", TRACKERS)
def test_tracker_survives_degenerate_detections(name, detections, scene):
    _track(name, scene, scene[0].references, detections)


@pytest.mark.timeout(TIMEOUT)
@pytest.mark.parametrize("case", ["one_point", "same_point", "only_table", "no_colours"])
@pytest.mark.parametrize("name", TRACKERS)
def test_tracker_survives_hostile_frame(name, case, scene):
    seq, frames, truth = scene
    tracker = _build("tracker", name)
    refs = seq.references
    tracker.reset(frames[0], _detections(refs, "moved"), refs)
    bad = hostile_frames(frames[1], truth.frames[1].point_object_ids == 0)[case]()
    out = tracker.update(bad, _detections(truth.frames[1].targets, "moved"))
    _check_tracked(out, refs)
    out = tracker.update(frames[2], _detections(truth.frames[2].targets, "moved"))  # and it goes on
    _check_tracked(out, refs)


@pytest.mark.timeout(TIMEOUT)
@pytest.mark.parametrize("name", TRACKERS)
def test_tracker_survives_a_target_outside_the_view(name, scene):
    refs = scene[0].references
    far = np.eye(4)
    far[:3, 3] = [4.0, -3.0, 5.0]  # metres away from the cloud, outside the image
    behind = np.eye(4)
    behind[2, 3] = -2.0  # behind the camera
    targets = tz.GraspGroup.concat([refs[:1].transform(far), refs[1:2].transform(behind), refs[2:]])
    _track(name, scene, targets, "moved")


@pytest.mark.timeout(TIMEOUT)
@pytest.mark.parametrize("name", TRACKERS)
def test_tracker_with_no_targets_outputs_nothing(name, scene):
    seq, frames, truth = scene
    tracker = _build("tracker", name)
    tracker.reset(frames[0], _detections(seq.references, "moved"), tz.GraspGroup.empty())
    out = tracker.update(frames[1], _detections(truth.frames[1].targets, "moved"))
    assert isinstance(out, tz.GraspGroup) and len(out) == 0


def test_malformed_detections_are_refused_where_they_enter():
    grasps = tz.GraspGroup.from_parts(np.repeat(np.eye(3)[None], 3, 0), np.zeros((3, 3)))
    with pytest.raises(InputError, match="GraspGroup"):
        tz.Detections(np.zeros((3, 17)))
    with pytest.raises(InputError, match=r"seed_features must have shape \(3, C\)"):
        tz.Detections(grasps, np.zeros((2, 8), np.float32))
    with pytest.raises(InputError, match="seed_features contain NaN"):
        tz.Detections(grasps, np.full((3, 8), np.nan, np.float32))
    with pytest.raises(InputError, match="global_feature must have shape"):
        tz.Detections(grasps, None, np.zeros((2, 8), np.float32))
    with pytest.raises(InputError, match="global_feature contains NaN"):
        tz.Detections(grasps, None, np.array([0.0, np.inf], np.float32))
    ok = tz.Detections(grasps, np.zeros((3, 8), np.float32), np.zeros(8, np.float32))
    assert ok.seed_features.shape == (3, 8)


def test_a_frame_without_colours_is_grey():
    seq = make_sequence(num_frames=1)
    f = next(iter(seq.frames()))
    grey = _frame_like(f, f.points, None)
    assert grey.colors.shape == f.points.shape and np.all(grey.colors == NO_COLOUR)
