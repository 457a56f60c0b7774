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


@dataclass(frozen=True)
class Crossing:
    """Look-alike objects passing each other on the tray (the ``crossing`` of multi-object scenes).

    Object k's tray-frame offset (dx, dy) moves along ``direction[k]`` (unit (2,)) by
    ``amp[k] * sin(omega * t + phase)`` from its base offset; ``amp[k]`` = 0 keeps it still on the tray.
    Two objects on neighbouring lanes with opposite directions are side by side, as close as
    their lanes allow, whenever ``sin(omega * t + phase)`` = 0.
    """

    direction: tuple[tuple[float, float], ...]
    amp: tuple[float, ...]
    omega: float
    phase: float

    def shift(self, t: float) -> np.ndarray:
        """(K, 3) each object's tray-frame displacement (dx, dy, 0) from its base offset at time t (s)."""
        return self._along(np.asarray(self.amp) * np.sin(self.omega * t + self.phase))

    def rate(self, t: float) -> np.ndarray:
        """(K, 3) the time derivative of :meth:`shift` (m/s in the tray frame)."""
        return self._along(np.asarray(self.amp) * self.omega * np.cos(self.omega * t + self.phase))

    def _along(self, length: np.ndarray) -> np.ndarray:
        """(K,) signed lengths -> (K, 3) tray-frame vectors (dx, dy, 0) along each object's direction."""
        d = np.asarray(self.direction, dtype=np.float64) * length[:, None]
        return np.concatenate([d, np.zeros((len(d), 1))], axis=1)

    def moving(self) -> np.ndarray:
        """(K,) bool: which objects move on the tray."""
        return np.asarray(self.amp) > 0

    def peak_speed(self) -> float:
        """The largest speed (m/s) of an object relative to the tray."""
        return float(np.max(np.asarray(self.amp) * self.omega, initial=0.0))

    def to_dict(self) -> dict:
        """JSON-ready form (for env options)."""
        return {"direction": [list(d) for d in self.direction], "amp": list(self.amp), "omega": self.omega, "phase": self.phase}

    @classmethod
    def from_dict(cls, d: dict) -> Crossing:
        """Inverse of :meth:`to_dict`."""
        return cls(tuple(tuple(float(x) for x in v) for v in d["direction"]), tuple(float(a) for a in d["amp"]),
                   float(d["omega"]), float(d["phase"]))


def crossing_layout(rng: np.random.Generator, radii: np.ndarray, speed: float, amp: float = 0.06,
                    gap_range: tuple[float, float] = (0.005, 0.015),
                    first_meeting_s: tuple[float, float] = (2.0, 3.5)) -> tuple[np.ndarray, Crossing]:
    """Base offsets (K, 3) and the :class:`Crossing` of K >= 2 objects of bounding radii ``radii`` (K,) m.

    The objects stand side by side on parallel lanes through the tray centre, ``gap_range`` (m)
    apart at their closest (bounding circles, so they never touch whatever their yaw). Objects 0
    and 1 run along their lanes in opposite directions, ``amp`` (m) either way at up to ``speed``
    (m/s), so they meet side by side first between ``first_meeting_s`` (s; the arm reaches its ready
    pose 1.5 s after the start, and aligns on its target in the next 1-2 s) and again every half period;
    the others stand on further lanes beside object 0, at the crossing point, so object 0 passes
    between two look-alikes.
    """
    radii = np.asarray(radii, dtype=np.float64)
    k = len(radii)
    a = float(rng.uniform(-np.pi, np.pi))
    u, n = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    gaps = rng.uniform(*gap_range, size=k)
    # lane positions along n: object 1, object 0, then 2, 3, ... beside object 0
    order = [1, 0] + list(range(2, k))
    lanes = np.zeros(k)
    for j in range(1, k):
        prev, cur = order[j - 1], order[j]
        lanes[cur] = lanes[prev] + radii[prev] + radii[cur] + gaps[cur]
    lanes -= 0.5 * (lanes[0] + lanes[1])
    base = np.zeros((k, 3))
    base[:, :2] = lanes[:, None] * n[None]
    base[:, 2] = rng.uniform(-np.pi, np.pi, k)
    omega = speed / amp if speed > 0 else 0.0
    t_meet = float(rng.uniform(*first_meeting_s))
    phase = float(-omega * t_meet)
    amps = np.zeros(k)
    if omega > 0:
        amps[:2] = amp
    dirs = np.zeros((k, 2))
    dirs[0], dirs[1] = u, -u
    dirs[2:] = u
    cross = Crossing(tuple(tuple(float(x) for x in d) for d in dirs), tuple(float(x) for x in amps), float(omega), phase)
    return base, cross
