"""The follow phase: every perception tick, track the target and keep the TCP at the pre-grasp
pose, until it is aligned and the grasp is executed, or a fault ends the episode."""

from __future__ import annotations

import numpy as np

from tracking_zoo.grasps import GraspGroup

from . import frames
from .grasping import execute
from .observation import Observation
from .parts import EpisodeParts
from .search import Found
from .velocity import VelocityEstimate

Errors = tuple[float, float, float]
Drawn = tuple[np.ndarray, float, float]


class Follow:
    """Track and align from the search's ``found`` target (ready camera ``ready_cam`` (4, 4)).

    State between ticks: the tracked grasp (None while lost) seen at ``tracked_t`` and the
    positions it was seen at (``vel_fit``, whose line gives ``vel``); when it was last seen and
    since when it is lost;
    since when the IK or the reach fails; whether a perception came since a called-off approach.
    """

    def __init__(self, p: EpisodeParts, found: Found, ready_cam: np.ndarray, t_start: float) -> None:
        self.p, self.ready_cam, self.t_start = p, ready_cam, t_start
        now = p.env.sim_time
        self.tracked: GraspGroup | None = found.target
        self.vel_fit = VelocityEstimate(p.cfg.velocity_window_s, p.cfg.max_object_speed_est_mps)
        self.vel_fit.seen(now, self.position(found.target))
        self.tracked_t = now
        self.last_grasp = found.target  # the last tracked grasp, where re-acquisition looks
        # simulated time between perceptions
        self.interval = p.cfg.tick_s if p.cfg.tick_mode == "fixed" else found.wait
        self.last_seen = now
        self.lost_since: float | None = None
        self.ik_fail_since: float | None = None
        self.reach_fail_since: float | None = None
        self.fresh = True  # a perception since the last called-off approach
        self.updates = 0  # perceptions that tracked the target

    def run(self) -> None:
        """Tick until the grasp is executed (outcome set) or a fault sets the reason."""
        p, cfg, st = self.p, self.p.cfg, self.p.stats
        while True:
            now = p.env.sim_time
            if now - self.t_start > cfg.max_tracking_s:
                st.reason = "timeout"
                return
            goal, errors, drawn = self.aim(now)
            if goal is None:
                return
            if (errors is not None and self.fresh and errors[0] < cfg.exec_xy_m and errors[1] < cfg.exec_dist_m
                    and errors[2] < np.deg2rad(cfg.exec_rot_deg)):
                st.time_to_execute_s = float(now - self.t_start)
                if execute(p, self.tracked, self.tracked_t, self.vel if cfg.predict else np.zeros(3), self.ready_cam):
                    return
                self.fresh = False  # called off: align again on the next perception
                continue
            if not self.tick(now, goal, errors, drawn):
                return

    def aim(self, now: float) -> tuple[np.ndarray | None, Errors | None, Drawn | None]:
        """(this tick's TCP goal (4, 4), the TCP's errors to the pre-grasp or None, the tracked grasp
        drawn as (world pose, width, depth) or None). With prediction the grasp is carried along the
        estimated velocity to now (for the errors) and one tick further (for the goal, which acts
        over the next tick). Out of reach: the hover pose; goal None once that lasted too long."""
        p, cfg, st = self.p, self.p.cfg, self.p.stats
        if self.tracked is None:
            return p.arm.hover_pose(), None, None
        gw, tcp_seen = p.reach.grasp_tcp(self.tracked, self.ready_cam)
        tcp_goal, tcp_lead = tcp_seen.copy(), tcp_seen.copy()
        if cfg.predict:
            tcp_goal[:3, 3] += self.vel * (now - self.tracked_t)
            tcp_lead[:3, 3] += self.vel * (now - self.tracked_t + self.interval + cfg.arm_lag_s)
        width = float(self.tracked.widths[0])
        drawn = (gw, width, float(self.tracked.depths[0]))
        if p.reach.reachable(gw, tcp_goal, width):
            st.out_of_reach_ticks += 1
            self.reach_fail_since = now if self.reach_fail_since is None else self.reach_fail_since
            if now - self.reach_fail_since > cfg.fault_timeout_s:
                st.reason = "out_of_reach"
                return None, None, drawn
            return p.arm.hover_pose(), None, drawn
        self.reach_fail_since = None
        errors = frames.pose_errors(p.arm.tcp(), frames.retreat(tcp_goal, cfg.pregrasp_back_m))
        return frames.retreat(tcp_lead, cfg.pregrasp_back_m), errors, drawn

    def tick(self, now: float, goal: np.ndarray, errors: Errors | None, drawn: Drawn | None) -> bool:
        """One perception tick: observe, command ``goal``, perceive, let the simulated time run on
        by the tick or (measured mode) the perception's latency; False when a fault ended the episode."""
        p, st = self.p, self.p.stats
        ob = p.eyes.observe(self.ready_cam, self.around(now))
        p.eyes.log_tick(now, ob, drawn, p.arm.tcp(), errors, "align" if self.tracked is not None else "lost")
        st.ticks += 1
        # The command from the last perception acts until the next one is done: one tick, or
        # (measured mode) the time the next detect + track takes.
        if not self.command(goal, now):
            return False
        new, latency, rejected = self.perceive(ob, now)
        p.judge.watch()
        if new is not None and ob is not None:
            if p.cfg.centre_reach_m > 0:
                new = p.eyes.centred(new, ob)
            p.judge.count_switch(ob, new)
        self.interval = p.eyes.wait_for(latency)
        st.latency_ms.append(1e3 * self.interval)
        p.arm.advance(self.interval)
        return self.update(new, ob, now, rejected)

    def around(self, now: float, predict: bool = True) -> np.ndarray:
        """(3,) world: where the target should be now, the last tracked grasp carried (in x and y,
        with ``predict``) along the estimated velocity since it was seen: the centre of the cloud's
        crop (``crop_m``) and of the re-acquisition's search."""
        centre = (self.ready_cam @ self.last_grasp.poses[0])[:3, 3].copy()
        if predict:
            centre[:2] += self.vel[:2] * (now - self.last_seen)
        return centre

    @property
    def vel(self) -> np.ndarray:
        """The tracked target's estimated velocity (3,) m/s, world axes (``velocity.VelocityEstimate``)."""
        return self.vel_fit.vel

    def position(self, grasp: GraspGroup) -> np.ndarray:
        """(3,) the translation of ``grasp`` (one row, ready camera frame) turned into the world's axes
        (about the ready camera's origin: the velocity needs only its differences)."""
        return self.ready_cam[:3, :3] @ grasp.translations[0]

    def command(self, goal: np.ndarray, now: float) -> bool:
        """Command ``goal`` within the speed caps; False once the IK has failed for ``fault_timeout_s``."""
        p, cfg, st = self.p, self.p.cfg, self.p.stats
        if p.arm.set_command(p.arm.limited(goal, self.interval)):
            self.ik_fail_since = None
            return True
        st.ik_failures += 1
        self.ik_fail_since = now if self.ik_fail_since is None else self.ik_fail_since
        if now - self.ik_fail_since > cfg.fault_timeout_s:
            st.reason = "ik_failure"
            return False
        return True

    def perceive(self, ob: Observation | None, now: float) -> tuple[GraspGroup | None, float, bool]:
        """(the newly tracked grasp or None, the perception's latency in s, whether its output was
        rejected). A target out of reach for ``regrasp_after_s`` is replaced by the nearest reachable
        detection around it; one lost for ``reacquire_after_s`` is looked for where it was last seen."""
        p, cfg, st = self.p, self.p.cfg, self.p.stats
        if ob is None:
            st.out_of_view_ticks += 1
            return None, 0.0, False
        new, latency, det = p.eyes.perceive(ob)
        if det is None:
            return None, latency, True
        if (new is not None and self.reach_fail_since is not None and cfg.regrasp_after_s > 0
                and now - self.reach_fail_since > cfg.regrasp_after_s):
            # The same part of the object, seen another way.
            swap = p.eyes.retarget(ob, det, self.ready_cam, (self.ready_cam @ new.poses[0])[:3, 3])
            if swap is not None:
                new, self.reach_fail_since = swap, None
                st.regrasps += 1
        if new is None and self.lost_since is not None and now - self.lost_since > cfg.reacquire_after_s:
            # Carried along its estimated velocity since (it moved on while lost).
            new = p.eyes.retarget(ob, det, self.ready_cam, self.around(now, cfg.reacquire_predict))
            if new is not None:
                st.reacquisitions += 1
        return new, latency, False

    def update(self, new: GraspGroup | None, ob: Observation | None, t_obs: float, rejected: bool) -> bool:
        """Take the perception at ``t_obs``: the new grasp and its velocity estimate, or a lost tick;
        a rejected perception leaves the last estimate standing (until ``lost_timeout_s``).
        False once the target has been lost for ``lost_timeout_s``."""
        p, cfg, st = self.p, self.p.cfg, self.p.stats
        if new is not None:
            self.vel_fit.seen(t_obs, self.position(new))
            self.tracked, self.tracked_t, self.last_grasp = new, t_obs, new
            self.last_seen, self.lost_since, self.fresh = t_obs, None, True
            self.updates += 1
            p.picture("pre-grasp", ob, new, self.ready_cam)
            return True
        if rejected and self.tracked is not None and p.env.sim_time - self.last_seen <= cfg.lost_timeout_s:
            return True
        st.lost_ticks += 1
        if st.lost_ticks == 1:
            st.first_lost_s, st.tracked_before_lost = float(t_obs - self.t_start), float(self.updates)
        self.tracked = None
        self.lost_since = t_obs if self.lost_since is None else self.lost_since
        if p.env.sim_time - self.last_seen > cfg.lost_timeout_s:
            st.reason = "target_lost"
            return False
        return True
