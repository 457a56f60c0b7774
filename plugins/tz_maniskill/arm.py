"""The Panda's tool centre point (TCP) under end-effector pose commands (``pd_ee_pose``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import torch

from tracking_zoo.geometry import invert_pose, rotation_angle

from . import frames


class Arm:
    """The episode's robot: TCP poses (4, 4, world) commanded one control step at a time.

    ``env``: the unwrapped MovingGraspEnv; ``cfg``: the executor's Config (speed caps, ready and
    hover heights). ``command`` is the last commanded TCP pose, ``gripper_open`` 1 (open) or -1.
    """

    def __init__(self, env: Any, cfg: Any) -> None:
        self.env, self.cfg = env, cfg
        self.ctrl_dt = 1.0 / env.control_freq
        self.base = frames.sapien_pose_to_matrix(env.agent.robot.pose.p[0].numpy(), env.agent.robot.pose.q[0].numpy())
        self.base_inv = invert_pose(self.base)
        self.gripper_open = 1.0
        self.command = self.tcp()

    def tcp(self) -> np.ndarray:
        """Current TCP pose (4, 4), world."""
        p = self.env.agent.tcp.pose
        return frames.sapien_pose_to_matrix(p.p[0].numpy(), p.q[0].numpy())

    def set_command(self, pose: np.ndarray) -> bool:
        """Command a TCP pose (world); False when the IK found no solution (the arm then holds)."""
        self.command = pose
        action = frames.matrix_to_pd_ee_action(self.base_inv @ pose, self.gripper_open)
        self.env.agent.set_action(torch.from_numpy(action[None]))
        ctrl = self.env.agent.controller.controllers["arm"]
        # PDEEPoseController keeps the start joint target (the same tensor) when its IK fails.
        return ctrl._target_qpos is not ctrl._start_qpos

    def advance(self, seconds: float) -> None:
        """Simulate ``seconds`` (rounded up to control steps, at least one) with the current command."""
        steps = max(1, int(math.ceil(seconds / self.ctrl_dt - 1e-9)))
        self.env.advance(None, steps)

    def move_to(self, goal: np.ndarray, seconds: float, follow: np.ndarray | None = None) -> bool:
        """Straight-line TCP motion to ``goal`` over ``seconds``, shifting by ``follow`` (3,) m/s; False on IK failure."""
        start = self.command.copy()
        steps = max(1, int(round(seconds / self.ctrl_dt)))
        ok = True
        for i in range(1, steps + 1):
            s = i / steps
            pose = goal.copy()
            pose[:3, 3] = (1 - s) * start[:3, 3] + s * goal[:3, 3]
            if follow is not None:
                pose[:3, 3] += follow * i * self.ctrl_dt
            ok &= self.set_command(pose)
            self.env.advance(None, 1)
        return ok

    def follow(self, goal: np.ndarray, seconds: float, velocity: np.ndarray, lead: np.ndarray) -> None:
        """Carry ``goal`` (4, 4, in place) along ``velocity`` (3,) m/s for ``seconds``, commanding it shifted by ``lead`` (3,)."""
        for _ in range(max(1, int(round(seconds / self.ctrl_dt)))):
            goal[:3, 3] += velocity * self.ctrl_dt
            pose = goal.copy()
            pose[:3, 3] += lead
            self.set_command(pose)
            self.env.advance(None, 1)

    def limited(self, goal: np.ndarray, dt: float) -> np.ndarray:
        """``goal`` limited to what the TCP may travel from the last command in ``dt`` s (speed caps)."""
        from scipy.spatial.transform import Rotation, Slerp

        out = goal.copy()
        d = goal[:3, 3] - self.command[:3, 3]
        n = np.linalg.norm(d)
        max_d = self.cfg.max_tcp_speed_mps * dt
        if n > max_d:
            out[:3, 3] = self.command[:3, 3] + d * (max_d / n)
        ang = float(rotation_angle(self.command[:3, :3].T @ goal[:3, :3]))
        max_a = np.deg2rad(self.cfg.max_tcp_rot_speed_dps) * dt
        if ang > max_a:
            slerp = Slerp([0, 1], Rotation.from_matrix(np.stack([self.command[:3, :3], goal[:3, :3]])))
            out[:3, :3] = slerp([max_a / ang]).as_matrix()[0]
        return out

    def hover_pose(self) -> np.ndarray:
        """Where to wait when the target is lost or out of reach: up by ``hover_up_m`` (capped at the ready height)."""
        pose = self.command.copy()
        pose[2, 3] = min(self.cfg.ready_height_m, pose[2, 3] + self.cfg.hover_up_m)
        return pose

    def go_ready(self) -> np.ndarray | None:
        """Move to the ready pose (above the workspace centre, pointing down, in the rest orientation)
        and settle; returns it (4, 4), or None when the IK found no way there."""
        cfg = self.cfg
        ready = self.tcp()
        ready[:3, 3] = [cfg.workspace_centre[0], cfg.workspace_centre[1], cfg.ready_height_m]
        self.command = self.tcp()
        if not self.move_to(ready, 1.0):
            return None
        self.advance(0.5)
        return ready
