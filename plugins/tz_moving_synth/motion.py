"""Scene layout and smooth random SE(3) trajectories without interpenetration.

Each moving object drives like a slowly steering vehicle on the table: a speed
and a yaw rate that drift (Ornstein-Uhlenbeck) inside their configured ranges,
a heading that turns smoothly, steered back towards the workspace and around
neighbours; on top, a slow tilt oscillation about a horizontal axis and, for
some objects, a lift off the table. The height is set so the lowest point of
the posed mesh never goes below the table. Every sub-step is checked against
all other objects with :class:`Collider`; a blocked object tries other
headings, else waits one step.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation

from tracking_zoo.geometry import make_pose

from .collision import Collider

MARGIN = 0.003  # m: smallest clearance allowed between two objects
PLACE_MARGIN = 0.01  # m: clearance when placing objects in frame 0


@dataclass
class Body:
    """State of one object during the simulation (world frame, z up)."""

    hull: np.ndarray  # (H, 3) convex-hull vertices in the object frame
    radius: float  # horizontal bounding radius about the object's z axis, m
    moving: bool
    pos: np.ndarray = field(default_factory=lambda: np.zeros(2))
    heading: float = 0.0
    speed: float = 0.0
    speed_mean: float = 0.0
    yaw: float = 0.0
    yaw_rate: float = 0.0
    yaw_rate_mean: float = 0.0
    turn: float = 0.0
    tilt_axis: float = 0.0
    tilt_amp: float = 0.0
    tilt_freq: float = 0.0
    tilt_phase: float = 0.0
    lift_height: float = 0.0
    lift_freq: float = 0.0
    lift_phase: float = 0.0

    def pose(self, t: float, pos: np.ndarray | None = None, yaw: float | None = None) -> np.ndarray:
        """World-from-object pose (4, 4) at time t (s), optionally with another position / yaw."""
        pos = self.pos if pos is None else pos
        yaw = self.yaw if yaw is None else yaw
        alpha = self.tilt_amp * np.sin(2 * np.pi * self.tilt_freq * t + self.tilt_phase)
        axis = np.array([np.cos(self.tilt_axis), np.sin(self.tilt_axis), 0.0])
        R = Rotation.from_rotvec(alpha * axis).as_matrix() @ Rotation.from_rotvec([0.0, 0.0, yaw]).as_matrix()
        lift = self.lift_height * 0.5 * (1 - np.cos(2 * np.pi * self.lift_freq * t + self.lift_phase))
        z = lift - float((self.hull @ R.T)[:, 2].min())
        return make_pose(R, np.array([pos[0], pos[1], z]))


@dataclass
class MotionSettings:
    """Ranges of the motion model (SI units)."""

    fps: float = 10.0
    min_speed: float = 0.05
    max_speed: float = 0.3
    min_rot_speed: float = np.deg2rad(20.0)
    max_rot_speed: float = np.deg2rad(90.0)
    max_tilt: float = np.deg2rad(12.0)
    lift_prob: float = 0.3
    substeps: int = 2
    soft_radius: float = 0.26  # m: heading is steered back inside this radius around the centre
    attract: bool = False  # identical scenes: steer towards the nearest other object


def _wrap(a: float) -> float:
    return float((a + np.pi) % (2 * np.pi) - np.pi)


def init_bodies(meshes: list, moving: list[bool], rng: np.random.Generator, s: MotionSettings) -> list[Body]:
    """Bodies with random motion parameters (positions not yet placed)."""
    bodies = []
    for mesh, mov in zip(meshes, moving):
        hull = np.asarray(mesh.convex_hull.vertices, dtype=np.float64)
        b = Body(hull=hull, radius=float(np.linalg.norm(hull[:, :2], axis=1).max()), moving=mov)
        b.yaw = rng.uniform(-np.pi, np.pi)
        if mov:
            b.speed_mean = rng.uniform(s.min_speed, s.max_speed)
            b.speed = b.speed_mean
            b.heading = rng.uniform(-np.pi, np.pi)
            b.yaw_rate_mean = rng.choice([-1.0, 1.0]) * rng.uniform(s.min_rot_speed, s.max_rot_speed)
            b.yaw_rate = b.yaw_rate_mean
            b.tilt_axis = rng.uniform(-np.pi, np.pi)
            b.tilt_amp = rng.uniform(0.0, s.max_tilt)
            b.tilt_freq = rng.uniform(0.1, 0.3)
            b.tilt_phase = rng.uniform(-np.pi, np.pi)
            if rng.random() < s.lift_prob:
                b.lift_height = rng.uniform(0.02, 0.08)
                b.lift_freq = rng.uniform(0.1, 0.25)
                b.lift_phase = rng.uniform(-np.pi, np.pi)
        bodies.append(b)
    return bodies


def place(bodies: list[Body], collider: Collider, rng: np.random.Generator, radius: float, tries: int = 400) -> None:
    """Place the bodies at random in a disk of ``radius`` (m), at least PLACE_MARGIN apart.

    Raises RuntimeError when no layout is found (the caller resamples the scene).
    """
    placed: list[int] = []
    for i, b in enumerate(bodies):
        for _ in range(tries):
            r = radius * np.sqrt(rng.random())
            phi = rng.uniform(-np.pi, np.pi)
            b.pos = np.array([r * np.cos(phi), r * np.sin(phi)])
            Ti = b.pose(0.0)
            if all(collider.clearance(i, j, Ti, bodies[j].pose(0.0)) >= PLACE_MARGIN for j in placed):
                placed.append(i)
                break
        else:
            raise RuntimeError("could not place the objects without overlap")


def _ou(x: float, mean: float, theta: float, sigma: float, dt: float, rng: np.random.Generator) -> float:
    return x + theta * (mean - x) * dt + sigma * np.sqrt(dt) * rng.standard_normal()


def simulate(
    bodies: list[Body], collider: Collider, num_frames: int, rng: np.random.Generator, s: MotionSettings
) -> tuple[np.ndarray, float]:
    """Run the motion; return world-from-object poses (T, K, 4, 4) and the smallest clearance seen (m)."""
    dt = 1.0 / (s.fps * s.substeps)
    K = len(bodies)
    poses = np.zeros((num_frames, K, 4, 4))
    current = [b.pose(0.0) for b in bodies]
    min_gap = np.inf
    for i in range(K):
        for j in range(i + 1, K):
            min_gap = min(min_gap, collider.clearance(i, j, current[i], current[j]))
    poses[0] = np.stack(current)
    for f in range(1, num_frames):
        for sub in range(s.substeps):
            t = (f - 1 + (sub + 1) / s.substeps) / s.fps
            t_prev = t - dt
            for i, b in enumerate(bodies):
                if not b.moving:
                    continue
                b.speed = float(np.clip(_ou(b.speed, b.speed_mean, 0.5, 0.08, dt, rng), s.min_speed, s.max_speed))
                mag = float(np.clip(_ou(abs(b.yaw_rate), abs(b.yaw_rate_mean), 0.5, 0.4, dt, rng), s.min_rot_speed, s.max_rot_speed))
                b.yaw_rate = np.sign(b.yaw_rate_mean) * mag
                b.turn = _ou(b.turn, 0.0, 1.0, 1.5, dt, rng)
                steer = b.turn + _steering(i, bodies, s)
                b.heading = _wrap(b.heading + float(np.clip(steer, -2.5, 2.5)) * dt)
                moved = False
                for offset in (0.0, np.pi / 3, -np.pi / 3, 2 * np.pi / 3, -2 * np.pi / 3, np.pi):
                    h = b.heading + offset
                    pos = b.pos + b.speed * dt * np.array([np.cos(h), np.sin(h)])
                    yaw = b.yaw + b.yaw_rate * dt
                    Ti = b.pose(t, pos, yaw)
                    gaps = [collider.clearance(i, j, Ti, current[j]) for j in range(K) if j != i]
                    if not gaps or min(gaps) >= MARGIN:
                        b.pos, b.yaw, b.heading = pos, yaw, _wrap(h)
                        current[i] = Ti
                        moved = True
                        if gaps:
                            min_gap = min(min_gap, min(gaps))
                        break
                if not moved:  # wait in place (tilt and lift frozen at the previous time)
                    b.heading = _wrap(b.heading + np.pi)
                    current[i] = b.pose(t_prev)
                    b.tilt_phase += -2 * np.pi * b.tilt_freq * dt
                    b.lift_phase += -2 * np.pi * b.lift_freq * dt
        poses[f] = np.stack(current)
    return poses, float(min_gap)


def _steering(i: int, bodies: list[Body], s: MotionSettings) -> float:
    """Turn rate (rad/s) towards the workspace and around (or, for identical scenes, towards) neighbours."""
    b = bodies[i]
    steer = 0.0
    r = float(np.linalg.norm(b.pos))
    if r > s.soft_radius:
        steer += 3.0 * _wrap(np.arctan2(-b.pos[1], -b.pos[0]) - b.heading) * min(1.0, (r - s.soft_radius) / 0.05)
    nearest, nearest_gap = None, np.inf
    for j, o in enumerate(bodies):
        if j == i:
            continue
        d = o.pos - b.pos
        gap = float(np.linalg.norm(d)) - b.radius - o.radius
        if gap < nearest_gap:
            nearest, nearest_gap = d, gap
        if not s.attract and gap < 0.03:
            away = np.arctan2(-d[1], -d[0])
            steer += 2.0 * _wrap(away - b.heading)
    if s.attract and nearest is not None and nearest_gap > 0.005:
        steer += 1.5 * _wrap(np.arctan2(nearest[1], nearest[0]) - b.heading)
    return steer


def camera_path(eye0: np.ndarray, moving: bool, num_frames: int, fps: float, max_speed: float, rng: np.random.Generator) -> np.ndarray:
    """(T, 3) camera positions: fixed, or a smooth sinusoidal drift of at most ``max_speed`` m/s."""
    t = np.arange(num_frames) / fps
    if not moving:
        return np.repeat(eye0[None], num_frames, axis=0)
    freq = rng.uniform(0.05, 0.15, size=3)
    speed = rng.uniform(0.3, 1.0, size=3) * max_speed / np.sqrt(3)
    amp = np.minimum(speed / (2 * np.pi * freq), 0.12)
    phase = rng.uniform(-np.pi, np.pi, size=3)
    return eye0 + amp * (np.sin(2 * np.pi * freq * t[:, None] + phase) - np.sin(phase))
