"""The nearest baseline."""

from __future__ import annotations

import numpy as np
from synthetic import OracleDetector, make_sequence

import tracking_zoo as tz
from tracking_zoo import registry
from tracking_zoo.eval.metrics import SequenceEvaluator
from tracking_zoo.geometry import make_pose


def _tracker(**kw):
    cls = registry.get("tracker", "nearest")
    return cls(cls.Config(**kw))


def test_follows_oracle_detections():
    seq = make_sequence(num_frames=6)
    det = OracleDetector(OracleDetector.Config(num_grasps=20, noise_m=0.002))
    tr = _tracker()
    ev = SequenceEvaluator(seq.truth(), seq.name)
    for j, frame in enumerate(seq.frames()):
        d = det.detect(frame)
        if j == 0:
            tr.reset(frame, d, seq.references)
            out = seq.references
        else:
            out = tr.update(frame, d)
            assert sorted(out.track_ids.tolist()) == [0, 1, 2, 3]
        ev.add(j, frame.points, out)
    r = ev.result()
    assert r.mgta == 1.0 and r.trans_err_cm < 1.0


def _det(t, R=None):
    t = np.atleast_2d(t)
    R = np.repeat(np.eye(3)[None], len(t), 0) if R is None else R
    return tz.Detections(tz.GraspGroup.from_parts(R, t))


def test_lost_when_too_far_then_recovers_and_may_share_detections():
    frame = next(make_sequence(num_frames=1).frames())
    refs = tz.GraspGroup.from_parts(np.repeat(np.eye(3)[None], 2, 0), [[0, 0, 0.5], [0.02, 0, 0.5]], track_ids=[0, 1])
    tr = _tracker(max_cost=2.0)
    tr.reset(frame, _det([0, 0, 0.5]), refs)
    assert len(tr.update(frame, _det([0.3, 0, 0.5]))) == 0  # 30 cm away: lost
    assert len(tr.update(frame, tz.Detections(tz.GraspGroup.empty()))) == 0
    out = tr.update(frame, _det([[0.01, 0, 0.5], [0.5, 0.5, 0.5]]))
    assert out.track_ids.tolist() == [0, 1]  # both targets take the one close detection
    assert np.allclose(out.translations, [[0.01, 0, 0.5]] * 2)


def test_flip_symmetric_distance():
    frame = next(make_sequence(num_frames=1).frames())
    refs = tz.GraspGroup.from_parts(np.eye(3)[None], [[0, 0, 0.5]], track_ids=[0])
    tr = _tracker(max_cost=1.0)
    tr.reset(frame, _det([0, 0, 0.5]), refs)
    flipped = make_pose(np.diag([1.0, -1, -1]), np.array([0.01, 0, 0.5]))
    turned = make_pose(np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]]), np.array([0.0, 0, 0.5]))
    out = tr.update(frame, _det(np.stack([turned[:3, 3], flipped[:3, 3]]), np.stack([turned[:3, :3], flipped[:3, :3]])))
    assert np.allclose(out.translations[0], [0.01, 0, 0.5])  # the flip costs nothing in rotation
