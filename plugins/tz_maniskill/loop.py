"""The closed loop of the paper's protocol (section 5.4), one episode at a time.

1. Ready pose; first frame: detect, take the best reachable grasp with object points between its
   fingers (``target_min_points``) as the target, reset the tracker.
2. Every perception tick (the measured detect + track latency in ``measured`` mode, or 0.1 s of
   simulated time in ``fixed`` mode):
   observe (the cloud within ``crop_m`` of where the target should be), detect, track; keep the
   TCP at the pre-grasp pose, ``pregrasp_back_m`` back along the tracked grasp's approach axis.
3. Execute when, together, XY < ``exec_xy_m``, 3D < ``exec_dist_m`` and rotation < ``exec_rot_deg``
   between the TCP and the pre-grasp pose: approach, close (following the estimated motion while
   the support moves on; in ``held`` mode the objects stop being driven), lift.
4. Success: the target object (not another one) is ``lift_m`` up and held there for ``hold_s``.

Faults are counted and end the episode with a reason, never with a crash: ``no_grasps``,
``target_lost`` (after hovering and trying to re-acquire), ``ik_failure``, ``out_of_reach``,
``out_of_view``, ``timeout``, ``grasp_failed``, ``wrong_object``, ``plugin_error``.
A frame whose detector or tracker output fails validation (NaN, a rotation that is not
orthonormal) ends nothing: it is dropped, counted (``rejected_frames``, the first message in
``rejected``) and the loop goes on to the next perception.
Ground truth (segmentation, object poses) is used only by the judge, never shown to the tracker.

The phases live in their own modules: :mod:`.search`, :mod:`.follow` (track and align),
:mod:`.grasping` (approach, close and lift, judge); what they share in :mod:`.parts`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tracking_zoo.errors import TrackingZooError

from .arm import Arm
from .follow import Follow
from .judge import Judge
from .observation import camera_pose_cv
from .parts import EpisodeParts
from .perception import Perception
from .pictures import EpisodeStrip
from .reach import Reach
from .recording import EpisodeRecorder
from .search import search
from .stats import EpisodeStats


class Episode:
    """One closed-loop episode on a reset environment (``env`` is the unwrapped MovingGraspEnv).

    ``object_names``: the scene's objects; ``rng``: the episode's generator (point subsampling);
    ``warmup``: shared by a run, the first detect and track are warm-up calls, untimed (as in
    tracking runs).
    """

    def __init__(self, env: Any, cfg: Any, detector: Any, tracker: Any, object_names: list[str],
                 rng: np.random.Generator, recorder: EpisodeRecorder, strip: EpisodeStrip | None = None,
                 warmup: dict | None = None) -> None:
        warmup = {"detector": False, "tracker": False} if warmup is None else warmup
        stats = EpisodeStats()
        arm = Arm(env, cfg)
        reach = Reach(cfg, arm, float(env.support_top()) if hasattr(env, "support_top") else 0.0)
        self.recorder = recorder
        self.parts = EpisodeParts(
            env, cfg, arm, reach, Perception(env, cfg, detector, tracker, reach, stats, rng, recorder, warmup),
            Judge(env, object_names, stats), stats, strip,
            # Objects stand on a support that keeps moving (physics) or stop when the gripper closes (held).
            support_moves=getattr(env, "motion_mode", "held") == "physics")

    def run(self) -> EpisodeStats:
        """Run to an outcome; faults set ``stats.reason``."""
        st = self.parts.stats
        try:
            self.phases()
        except TrackingZooError as exc:
            st.success, st.reason = False, f"plugin_error: {exc}"[:200]
        st.sim_s = float(self.parts.env.sim_time)
        self.recorder.close()
        return st

    def phases(self) -> None:
        """Ready pose, search, then follow (which approaches, closes, lifts and judges when aligned)."""
        p = self.parts
        ready = p.arm.go_ready()
        if ready is None:
            p.stats.reason = "ik_failure"
            p.stats.ik_failures += 1
            return
        ready_cam = camera_pose_cv(p.env.observe())  # the wrist camera at the ready pose
        p.reach.ready_rot = ready[:3, :3].copy()
        t_start = p.env.sim_time
        found = search(p, ready_cam, t_start)
        if found is None:
            return
        p.judge.fix_target(found.ob, found.target, ready_cam)
        Follow(p, found, ready_cam, t_start).run()
