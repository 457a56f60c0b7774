"""Smooth, bounded object motions on the table (pure numpy, no simulator).

A scene's objects ride a common planar rigid motion (a virtual tray): each object keeps its
offset in the tray frame, the tray moves along x/y sinusoids about a centre and turns about
the vertical with a sinusoidal yaw. Every coordinate is smooth, bounded in position, and its
peak speed and yaw rate are chosen not to exceed the configured limits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TrayMotion:
    """Planar motion of the tray: x/y = centre + amp * sin(omega * t + phase); yaw likewise.

    centre, amp, omega, phase: (2,) (m, m, rad/s, rad); yaw0, yaw_amp (rad), yaw_omega (rad/s), yaw_phase (rad).
    """

    centre: tuple[float, float]
    amp: tuple[float, float]
    omega: tuple[float, float]
    phase: tuple[float, float]
    yaw0: float
    yaw_amp: float
    yaw_omega: float
    yaw_phase: float

    def pose(self, t: float) -> np.ndarray:
        """(3,) tray x, y (m) and yaw (rad) at time t (s)."""
        c, a, w, p = (np.asarray(v, dtype=np.float64) for v in (self.centre, self.amp, self.omega, self.phase))
        xy = c + a * (np.sin(w * t + p) - np.sin(p))  # starts at the centre
        yaw = self.yaw0 + self.yaw_amp * (np.sin(self.yaw_omega * t + self.yaw_phase) - np.sin(self.yaw_phase))
        return np.array([xy[0], xy[1], yaw])

    def velocity(self, t: float) -> np.ndarray:
        """(3,) tray vx, vy (m/s) and yaw rate (rad/s) at time t (s)."""
        a, w, p = (np.asarray(v, dtype=np.float64) for v in (self.amp, self.omega, self.phase))
        v = a * w * np.cos(w * t + p)
        wz = self.yaw_amp * self.yaw_omega * np.cos(self.yaw_omega * t + self.yaw_phase)
        return np.array([v[0], v[1], wz])

    def object_pose(self, t: float, offset: np.ndarray) -> np.ndarray:
        """(3,) world x, y, yaw of an object whose tray-frame offset is (dx, dy, dyaw)."""
        x, y, yaw = self.pose(t)
        c, s = np.cos(yaw), np.sin(yaw)
        dx, dy, dyaw = offset
        return np.array([x + c * dx - s * dy, y + s * dx + c * dy, yaw + dyaw])

    def object_velocity(self, t: float, offset: np.ndarray) -> np.ndarray:
        """(3,) world vx, vy, yaw rate of that object (rigid-body velocity of the tray point)."""
        x, y, yaw = self.pose(t)
        vx, vy, wz = self.velocity(t)
        c, s = np.cos(yaw), np.sin(yaw)
        dx, dy, _ = offset
        rx, ry = c * dx - s * dy, s * dx + c * dy
        return np.array([vx - wz * ry, vy + wz * rx, wz])

    def to_dict(self) -> dict:
        """JSON-ready form (for env options and episodes.csv)."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}

    @classmethod
    def from_dict(cls, d: dict) -> TrayMotion:
        """Inverse of :meth:`to_dict`."""
        d = dict(d)
        for k in ("centre", "amp", "omega", "phase"):
            d[k] = tuple(float(x) for x in d[k])
        return cls(**d)


def sample_motion(
    rng: np.random.Generator,
    centre: tuple[float, float],
    max_speed: float,
    max_yaw_rate: float,
    max_offset: float = 0.0,
    amp_range: tuple[float, float] = (0.03, 0.07),
    yaw_amp_range: tuple[float, float] = (np.deg2rad(20.0), np.deg2rad(60.0)),
) -> TrayMotion:
    """A random tray motion whose peak object speed is at most ``max_speed`` (m/s).

    ``max_offset`` (m) is the farthest object's distance from the tray centre: its speed adds
    yaw_rate * offset, so the translational share is reduced to keep the total within the limit.
    ``max_speed`` = 0 and ``max_yaw_rate`` = 0 give a static scene.
    """
    yaw0 = float(rng.uniform(-np.pi, np.pi))
    if max_speed <= 0 and max_yaw_rate <= 0:
        return TrayMotion(tuple(centre), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), yaw0, 0.0, 0.0, 0.0)
    yaw_rate = float(rng.uniform(0.5, 1.0)) * max_yaw_rate
    if max_offset > 0 and yaw_rate * max_offset > 0.5 * max_speed:
        yaw_rate = 0.5 * max_speed / max_offset
    trans_speed = max(0.0, max_speed - yaw_rate * max_offset) * float(rng.uniform(0.6, 1.0))
    amp = rng.uniform(*amp_range, size=2)
    # Split the peak speed between the axes; sqrt(sum (a w)^2) bounds the peak of |v|.
    share = rng.dirichlet([2.0, 2.0])
    omega = np.sqrt(share) * trans_speed / amp
    phase = rng.uniform(-np.pi, np.pi, size=2)
    yaw_amp = float(rng.uniform(*yaw_amp_range))
    yaw_omega = yaw_rate / yaw_amp if yaw_amp > 0 else 0.0
    return TrayMotion(
        tuple(float(c) for c in centre),
        tuple(float(a) for a in amp),
        tuple(float(w) for w in omega),
        tuple(float(p) for p in phase),
        yaw0,
        yaw_amp,
        float(yaw_omega),
        float(rng.uniform(-np.pi, np.pi)),
    )
