"""What the phases of an episode share: the simulator, the arm, perception, the judge, the stats."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tracking_zoo.grasps import GraspGroup

from . import frames
from .arm import Arm
from .judge import Judge
from .observation import Observation, camera_view
from .perception import Perception
from .pictures import EpisodeStrip, Panel
from .reach import Reach
from .stats import EpisodeStats


@dataclass(eq=False)
class EpisodeParts:
    """One episode's pieces: ``env`` (the unwrapped MovingGraspEnv), ``cfg`` (the executor's Config),
    the arm, the reach limits, perception (detector and tracker), the judge (ground truth), the
    stats and the picture strip (None: no pictures). ``support_moves``: the objects stand on a
    support that keeps moving (physics) rather than stopping when the gripper closes (held)."""

    env: Any
    cfg: Any
    arm: Arm
    reach: Reach
    eyes: Perception
    judge: Judge
    stats: EpisodeStats
    strip: EpisodeStrip | None
    support_moves: bool

    def picture(self, name: str, ob: Observation | None, grasp: GraspGroup | np.ndarray | None,
                ready_cam: np.ndarray | None = None, depth: float = 0.0, width: float = 0.0) -> None:
        """Set panel ``name`` of the episode's strip: the camera view of ``ob`` (None: render now)
        with ``grasp`` drawn (a one-row group in the ready camera frame, or a world TCP pose (4, 4))."""
        if self.strip is None:
            return
        if ob is not None:
            image, K, cam, t = ob.image, np.asarray(ob.frame.intrinsics, dtype=np.float64), ob.camera_pose, ob.frame.timestamp
        else:
            (image, K, cam), t = camera_view(self.env.observe()), self.env.sim_time
        drawn = None
        if isinstance(grasp, GraspGroup):
            drawn = (ready_cam @ grasp.poses[0], float(grasp.widths[0]), float(grasp.depths[0]))
        elif grasp is not None:
            drawn = (frames.tcp_to_grasp(grasp, depth), width, depth)
        self.strip.add(name, Panel(image, K, cam, drawn, f"t={t:.1f}s"))
