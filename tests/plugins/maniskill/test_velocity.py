"""The target's velocity estimate: a line fit over a window, against differences of consecutive positions."""

import numpy as np
import pytest

from tz_maniskill import ManiSkillExecutor
from tz_maniskill.motion import sample_motion
from tz_maniskill.velocity import VelocityEstimate


def track(rng: np.random.Generator, n: int = 30, jump: float = 0.006, noise: float = 0.002):
    """A grasp point riding a sampled tray motion, seen every 60-120 ms, its position jumping as
    the tracked grasp moves to other spots of the object (``jump`` m each axis, on 3 ticks in 10)
    plus ``noise`` m: (times (n,), positions (n, 3), the true velocity (2,) at the last time)."""
    motion = sample_motion(rng, (0.0, 0.0), 0.10, np.deg2rad(45.0), max_offset=0.08)
    offset = np.array([*rng.uniform(-0.06, 0.06, 2), 0.0])
    t = np.cumsum(rng.uniform(0.06, 0.12, n))
    p = np.zeros((n, 3))
    spot = rng.normal(0.0, jump, 2)
    for k, tk in enumerate(t):
        if rng.random() < 0.3:
            spot = rng.normal(0.0, jump, 2)
        p[k, :2] = motion.object_pose(tk, offset)[:2] + spot + rng.normal(0.0, noise, 2)
    return t, p, motion.object_velocity(t[-1], offset)[:2]


def ema_of_differences(t: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The estimate the line fit replaced: an EMA (0.5) of consecutive differences per second."""
    v = np.zeros(3)
    for k in range(1, len(t)):
        v = 0.5 * v + 0.5 * (p[k] - p[k - 1]) / (t[k] - t[k - 1])
    return v


def final_errors(tracks, window_s: float) -> np.ndarray:
    """|estimate - truth| (m/s, horizontal) at each track's last time, for a fit over ``window_s``."""
    out = []
    for t, p, true in tracks:
        est = VelocityEstimate(window_s, max_speed=0.3)
        for tk, pk in zip(t, p):
            v = est.seen(tk, pk)
        out.append(np.linalg.norm(v[:2] - true))
    return np.array(out)


def test_the_default_fit_is_closer_than_an_ema_of_differences_on_jumpy_sinusoidal_tracks():
    rng = np.random.default_rng(0)
    tracks = [track(rng) for _ in range(300)]
    fit = final_errors(tracks, ManiSkillExecutor.Config().velocity_window_s)
    ema = np.array([np.linalg.norm(ema_of_differences(t, p)[:2] - true) for t, p, true in tracks])
    assert np.median(fit) < 0.9 * np.median(ema)
    assert np.percentile(fit, 90) < 0.7 * np.percentile(ema, 90)


def test_on_clean_tracks_a_line_lags_the_motion_by_about_half_its_window():
    """Without jumps or noise a line's slope is the velocity about half a window back: at 0.4 s the error
    is about half that at 0.8 s (why the default window is the shorter one)."""
    rng = np.random.default_rng(1)
    clean = [track(rng, jump=0.0, noise=0.0) for _ in range(200)]
    short, long = final_errors(clean, 0.4), final_errors(clean, 0.8)
    assert np.median(short) < 0.6 * np.median(long)
    assert np.median(short) < 0.006  # m/s


def test_a_straight_track_gives_its_velocity_once_three_positions_are_in_the_window():
    est = VelocityEstimate(0.8, max_speed=0.3)
    v = np.array([0.05, -0.02, 0.0])
    out = [est.seen(t, v * t + 0.1).copy() for t in (0.0, 0.1, 0.2, 0.3)]
    np.testing.assert_allclose(out[1], 0.0)  # two positions: no fit yet
    np.testing.assert_allclose(out[2], v, atol=1e-12)
    np.testing.assert_allclose(out[3], v, atol=1e-12)
    # Positions older than the window drop out: after a turn, only the new direction counts.
    for t in (1.3, 1.4, 1.5):
        w = est.seen(t, v * 0.3 + 0.1 + np.array([0.0, 0.04, 0.0]) * (t - 1.2))
    np.testing.assert_allclose(w, [0.0, 0.04, 0.0], atol=1e-12)


def test_too_fast_a_slope_and_a_stale_time_leave_the_estimate_standing():
    est = VelocityEstimate(0.8, max_speed=0.3)
    for t in (0.0, 0.1, 0.2):
        est.seen(t, np.array([0.05 * t, 0.0, 0.0]))
    np.testing.assert_allclose(est.vel, [0.05, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(est.seen(0.3, np.array([0.5, 0.0, 0.0])), [0.05, 0.0, 0.0], atol=1e-12)  # > 0.3 m/s
    np.testing.assert_allclose(est.seen(0.3, np.array([0.0, 9.0, 0.0])), [0.05, 0.0, 0.0], atol=1e-12)  # not later
    with pytest.raises(ValueError, match="window"):
        VelocityEstimate(0.0, max_speed=0.3)
