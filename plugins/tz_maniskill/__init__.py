"""Executor ``maniskill``: closed-loop reactive grasping of moving objects in ManiSkill 3 / SAPIEN 3.

Light on import: the simulator is imported only when episodes run (see :mod:`.runner`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import tracking_zoo as tz
from tracking_zoo.errors import ConfigError


class ManiSkillExecutor(tz.Executor):
    """Panda with a wrist camera grasping moving objects (the paper's section 5.4, in simulation).

    Inputs: a detector and a tracker from the registry; point clouds of the wrist camera in the
    frame of the camera at its ready pose (10 Hz perception tick by default).
    State kept: one simulator per run (scenes are swapped by reconfiguring it).
    Failure modes: counted per episode in ``episodes.csv`` (reason column), never raised.
    Cost: about 0.1 s of rendering per tick plus the detector and tracker; ~1 s per reconfigure.
    """

    name = "maniskill"

    @dataclass
    class Config:
        episodes: int = 3  # per scene
        scenes: str = "all"  # single | multi | all
        objects: str = "seen"  # a tracking_zoo.objects.library.load_object_set spec, or "primitives"
        num_single: int = 8
        num_multi: int = 6
        objects_per_multi_scene: int = 3
        max_speed_mps: float = 0.10
        max_yaw_rate_dps: float = 45.0
        crossing_speed_mps: float = 0.05  # multi-object scenes: two look-alikes pass each other on the tray at up to this speed (0: still on it)
        motion: str = "physics"  # physics (objects under gravity on a moving tray) | held (driven, gravity off)
        tray_friction: float = 0.6  # physics: friction coefficient of the tray's surface
        tick_s: float = 0.1
        tick_mode: str = "measured"  # measured (a command acts for detect + track's wall time) | fixed (tick_s)
        latency_clock: str = "wall"  # measured: wall (perf_counter) | cpu (process time: a loaded machine's wall time overstates latency)
        pregrasp_back_m: float = 0.02
        exec_xy_m: float = 0.01
        exec_dist_m: float = 0.04
        exec_rot_deg: float = 15.0
        predict: bool = True  # carry the tracked grasp along its estimated velocity
        max_tilt_deg: float = 45.0  # grasps further from straight down are not reachable
        min_tcp_height_m: float = 0.012
        max_reach_m: float = 0.80
        ready_height_m: float = 0.40
        hover_up_m: float = 0.03
        workspace_centre: list[float] = field(default_factory=lambda: [0.0, 0.0])
        workspace_radius_m: float = 0.30
        max_tcp_speed_mps: float = 0.35
        max_tcp_rot_speed_dps: float = 180.0
        max_wrist_turn_deg: float = 110.0  # beyond this from the ready orientation, take the grasp's flip
        max_object_speed_est_mps: float = 0.3
        velocity_window_s: float = 0.4  # the target's velocity: slope of a least-squares line through the positions seen within this long (velocity.py)
        arm_lag_s: float = 0.1  # lag of the arm's position loop behind a moving goal (commands lead by it)
        target_min_points: int = 10  # a target (first or re-acquired) has at least this many cloud points above the support between its fingers (0: any grasp)
        crop_m: float = 0.18  # follow: the cloud within this (x and y) of where the target should be, the rest of the workspace dropped (0: all of it)
        centre_reach_m: float = 0.03  # centre each tracked grasp on the points its fingers would close on, within this along the pads (0: off)
        approach_s: float = 0.3
        settle_s: float = 0.5  # after the approach, follow at most this long for the TCP to arrive
        settle_tol_m: float = 0.005
        abort_close_m: float = 0.01  # TCP further than this from the grasp after settling: back off, align again, never close (0: off)
        close_s: float = 0.6
        lift_m: float = 0.10
        lift_s: float = 1.0
        hold_s: float = 1.0
        max_search_s: float = 3.0  # no reachable grasp in the first frames for this long: no_grasps / out_of_reach
        max_tracking_s: float = 15.0
        lost_timeout_s: float = 4.0
        reacquire_after_s: float = 1.0
        reacquire_radius_m: float = 0.05
        regrasp_after_s: float = 1.0  # a target out of reach this long is replaced by the nearest reachable detection within reacquire_radius_m (0: off)
        reacquire_predict: bool = True  # look where the lost target's estimated motion has carried it
        fault_timeout_s: float = 2.0
        camera_width: int = 256
        camera_height: int = 192
        camera_fov_deg: float = 70.0
        max_points: int = 20000
        coacd_threshold: float = 0.05
        record: bool = True
        record_image_every: int = 5
        pictures: bool = True  # episodes/<n>.png: wrist-camera strip at detection, pre-grasp, close, lift
        episode_limit: int = 0  # > 0: stop after this many episodes in total (CI smoke runs)

    def __init__(self, cfg: Config) -> None:
        super().__init__(cfg)
        if cfg.motion not in ("physics", "held"):
            raise ConfigError(f"executor.motion must be 'physics' or 'held', got '{cfg.motion}'")
        if cfg.tick_mode not in ("fixed", "measured"):
            raise ConfigError(f"executor.tick_mode must be 'fixed' or 'measured', got '{cfg.tick_mode}'")
        if cfg.latency_clock not in ("wall", "cpu"):
            raise ConfigError(f"executor.latency_clock must be 'wall' or 'cpu', got '{cfg.latency_clock}'")
        if cfg.scenes not in ("single", "multi", "all"):
            raise ConfigError(f"executor.scenes must be 'single', 'multi' or 'all', got '{cfg.scenes}'")
        if cfg.velocity_window_s <= 0:
            raise ConfigError(f"executor.velocity_window_s must be > 0, got {cfg.velocity_window_s}")
        if cfg.episodes < 1:
            raise ConfigError(f"executor.episodes must be at least 1, got {cfg.episodes}")

    def run(self, detector: tz.Detector, tracker: tz.Tracker, run_dir: Path, seed: int) -> list[dict]:
        """Run ``episodes`` episodes per scene; one record per episode (see :class:`tracking_zoo.Executor`)."""
        from .runner import run_episodes

        return run_episodes(self.cfg, detector, tracker, Path(run_dir), seed)


@tz.hookimpl
def register_executors(register) -> None:
    register(ManiSkillExecutor)
