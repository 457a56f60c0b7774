"""Which grasps the arm can take: a grasp's TCP pose, the reach limits, the best reachable grasp."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tracking_zoo.conventions import PANDA_MAX_WIDTH
from tracking_zoo.geometry import rotation_angle
from tracking_zoo.grasps import GraspGroup

from . import frames
from .arm import Arm


class Reach:
    """Grasp geometry of one episode for ``arm``: ``floor`` is the support's top (m, world);
    ``ready_rot`` (3, 3), the ready pose's orientation, is set once the arm is there."""

    def __init__(self, cfg: Any, arm: Arm, floor: float) -> None:
        self.cfg, self.arm, self.floor = cfg, arm, floor
        self.ready_rot: np.ndarray | None = None

    def grasp_tcp(self, g: GraspGroup, ready_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(world grasp pose (4, 4), TCP pose (4, 4)) for a one-row group in the ready camera frame."""
        gw = ready_pose @ g.poses[0]
        # Of a grasp and its flip, keep the one nearer the current command (no needless wrist turn)
        # unless it is far from the ready orientation, the middle of the wrist joint's range.
        tcp = frames.grasp_to_tcp(gw, float(g.depths[0]), self.arm.command[:3, :3])
        if self.ready_rot is not None and rotation_angle(self.ready_rot.T @ tcp[:3, :3]) > np.deg2rad(self.cfg.max_wrist_turn_deg):
            tcp = frames.grasp_to_tcp(gw, float(g.depths[0]), self.ready_rot)
        return gw, tcp

    def reachable(self, g_world: np.ndarray, tcp: np.ndarray, width: float) -> str:
        """'' when reachable, else why: 'tilt', 'width', 'low', 'far'."""
        down = -g_world[:3, 0][2]
        if down < math.cos(np.deg2rad(self.cfg.max_tilt_deg)):
            return "tilt"
        if width > PANDA_MAX_WIDTH:
            return "width"
        if tcp[2, 3] < self.floor + self.cfg.min_tcp_height_m:
            return "low"
        if np.linalg.norm(tcp[:2, 3] - self.arm.base[:2, 3]) > self.cfg.max_reach_m:
            return "far"
        return ""

    def choose(self, grasps: GraspGroup, ready_pose: np.ndarray, near: np.ndarray | None = None,
               allowed: np.ndarray | None = None) -> int:
        """Index of the best reachable grasp (highest score; nearest to ``near`` (3,) world if given)
        among those ``allowed`` ((M,) bool; None: all), -1 if none."""
        best, best_key = -1, None
        for i in range(len(grasps)):
            if allowed is not None and not allowed[i]:
                continue
            gw, tcp = self.grasp_tcp(grasps[i], ready_pose)
            if self.reachable(gw, tcp, float(grasps.widths[i])):
                continue
            key = -float(grasps.scores[i]) if near is None else float(np.linalg.norm(gw[:3, 3] - near))
            if near is not None and key > self.cfg.reacquire_radius_m:
                continue
            if best_key is None or key < best_key:
                best, best_key = i, key
        return best
