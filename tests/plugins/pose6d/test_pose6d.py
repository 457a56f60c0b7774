"""The pose6d baseline on small synthetic scenes (open3d registration)."""

from __future__ import annotations

import pytest
from synthetic import make_sequence, move_camera, without_object

from tracking_zoo import registry
from tracking_zoo.errors import ConfigError
from tracking_zoo.eval.metrics import SequenceEvaluator


def _run(seq, **kw):
    cls = registry.get("tracker", "pose6d")
    tr = cls(cls.Config(**kw))
    ev = SequenceEvaluator(seq.truth(), seq.name)
    outs = []
    for j, frame in enumerate(seq.frames()):
        if j == 0:
            tr.reset(frame, None, seq.references)
            out = seq.references
        else:
            out = tr.update(frame, None)
        outs.append(out)
        ev.add(j, frame.points, out)
    return ev.result(), outs


@pytest.mark.parametrize("speed,turn", [(0.01, 4.0), (0.02, 10.0)])
def test_tracks_moving_objects(speed, turn):
    r, _ = _run(make_sequence(num_frames=8, speed=speed, turn_deg=turn, seed=1))
    assert r.mgta == 1.0
    assert r.trans_err_cm < 0.5 and r.rot_err_deg < 3.0


def test_moving_camera():
    r, _ = _run(move_camera(make_sequence(num_frames=7, speed=0.01, seed=2)))
    assert r.mgta == 1.0 and r.trans_err_cm < 0.5


@pytest.mark.parametrize("icp", ["colored", "point_to_point_then_plane"])
def test_other_icp_variants_track(icp):
    r, _ = _run(make_sequence(num_frames=5, seed=3), icp=icp)
    assert r.mgta == 1.0 and r.trans_err_cm < 0.5


def test_object_leaving_the_view_is_lost():
    seq = without_object(make_sequence(num_frames=6, seed=1), object_id=2, from_frame=3)
    r, outs = _run(seq)
    lost_ids = set(seq.truth().frames[0].targets.track_ids[seq.truth().frames[0].targets.object_ids == 2].tolist())
    for out in outs[3:]:
        assert not lost_ids & set(out.track_ids.tolist())
    assert r.fp == 0 and r.mgta == 1.0  # absent targets are don't-care, the others are tracked


def test_bad_icp_option():
    cls = registry.get("tracker", "pose6d")
    with pytest.raises(ConfigError, match="icp"):
        cls(cls.Config(icp="gicp"))


def test_poses_are_reprojected_onto_rotations():
    import numpy as np

    from tz_pose6d.tracker import rigid_poses

    T = np.eye(4)
    T[:3, :3] += 3e-4 * np.random.default_rng(0).random((3, 3))  # drift GraspGroup would refuse
    R = rigid_poses(T)[:3, :3]
    assert np.abs(R.T @ R - np.eye(3)).max() < 1e-12 and np.abs(R - T[:3, :3]).max() < 1e-3


def test_two_runs_are_bit_identical_on_one_open3d_thread():
    """threads=1 (the default) sets open3d's process-wide thread count, and two runs on the same
    sequence give the very same poses (on more threads open3d's ICP differs in the last bits)."""
    import numpy as np
    import open3d as o3d

    seq = make_sequence(num_frames=6, speed=0.02, turn_deg=10.0, seed=4)
    _, a = _run(seq)
    assert o3d.utility.get_max_threads() == 1
    _, b = _run(seq)
    assert len(a) == len(b) and any(len(x) for x in a[1:])
    for x, y in zip(a, b):
        assert np.array_equal(x.track_ids, y.track_ids) and np.array_equal(x.poses, y.poses)
