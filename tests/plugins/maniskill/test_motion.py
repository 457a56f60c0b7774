"""Object motions: smooth, bounded, within the speed limits."""

import numpy as np
import pytest

from tz_maniskill.motion import TrayMotion, sample_motion


@pytest.mark.parametrize("seed", range(5))
def test_speed_and_yaw_rate_limits_hold_for_every_object(seed):
    rng = np.random.default_rng(seed)
    m = sample_motion(rng, (0.0, 0.0), max_speed=0.10, max_yaw_rate=np.deg2rad(45), max_offset=0.12)
    t = np.linspace(0, 60, 6001)
    for offset in ([0, 0, 0], [0.085, 0.0, 1.0], [-0.06, 0.06, 0.0]):
        v = np.stack([m.object_velocity(ti, np.array(offset)) for ti in t])
        assert np.linalg.norm(v[:, :2], axis=1).max() <= 0.10 + 1e-9
        assert np.abs(v[:, 2]).max() <= np.deg2rad(45) + 1e-9
    # The motion stays near its centre (bounded amplitudes) and starts there.
    p = np.stack([m.pose(ti) for ti in t])
    assert np.abs(p[:, :2]).max() < 0.15
    np.testing.assert_allclose(m.pose(0.0)[:2], [0.0, 0.0], atol=1e-12)


def test_velocity_is_the_derivative_of_the_pose():
    m = sample_motion(np.random.default_rng(3), (0.02, -0.01), 0.1, np.deg2rad(45), 0.08)
    off = np.array([0.05, -0.03, 0.4])
    for t in (0.3, 2.0, 7.5):
        h = 1e-5
        num = (m.object_pose(t + h, off) - m.object_pose(t - h, off)) / (2 * h)
        np.testing.assert_allclose(m.object_velocity(t, off), num, atol=1e-6)


def test_static_and_round_trip():
    m = sample_motion(np.random.default_rng(0), (0.1, 0.2), 0.0, 0.0)
    assert np.allclose(m.velocity(3.0), 0.0)
    np.testing.assert_allclose(m.pose(5.0)[:2], [0.1, 0.2])
    m2 = sample_motion(np.random.default_rng(1), (0.0, 0.0), 0.1, 0.5, 0.1)
    assert TrayMotion.from_dict(m2.to_dict()) == m2


def test_crossing_look_alikes_pass_side_by_side_without_touching():
    from tz_maniskill.motion import Crossing, crossing_layout

    radii = np.array([0.03, 0.025, 0.035])
    for seed in range(5):
        base, cross = crossing_layout(np.random.default_rng(seed), radii, speed=0.05)
        t = np.linspace(0.0, 20.0, 4001)
        xy = np.stack([base[:, :2] + cross.shift(ti)[:, :2] for ti in t])  # (T, K, 2)
        for i, j in ((0, 1), (0, 2), (1, 2)):
            d = np.linalg.norm(xy[:, i] - xy[:, j], axis=1)
            assert d.min() >= radii[i] + radii[j] + 0.005 - 1e-9  # bounding circles never touch
        # objects 0 and 1 swap sides along their lanes, side by side (within 1.5 cm) first between 2 and 3.5 s
        d01 = np.linalg.norm(xy[:, 0] - xy[:, 1], axis=1)
        assert d01.min() <= radii[0] + radii[1] + 0.015 + 1e-9
        along = (xy[:, 0] - xy[:, 1]) @ np.asarray(cross.direction[0])
        swaps = t[1:][np.sign(along[1:]) != np.sign(along[:-1])]
        assert swaps.size >= 3 and 2.0 - 0.01 <= swaps[0] <= 3.5 + 0.01
        assert along.min() < -0.1 and along.max() > 0.1
        assert cross.peak_speed() <= 0.05 + 1e-12 and not cross.moving()[2]
        assert Crossing.from_dict(cross.to_dict()) == cross
        h = 1e-5
        np.testing.assert_allclose(cross.rate(2.0), (cross.shift(2.0 + h) - cross.shift(2.0 - h)) / (2 * h), atol=1e-8)
