"""The closed loop of the paper's protocol (section 5.4), one episode at a time.

1. Ready pose; first frame: detect, take the best reachable grasp as the target, reset the tracker.
2. Every perception tick (the measured detect + track latency in ``measured`` mode, or 0.1 s of
   simulated time in ``fixed`` mode):
   observe, detect, track; keep the TCP at the pre-grasp pose, ``pregrasp_back_m`` back along the
   tracked grasp's approach axis.
3. Execute when, together, XY < ``exec_xy_m``, 3D < ``exec_dist_m`` and rotation < ``exec_rot_deg``
   between the TCP and the pre-grasp pose: approach, close (following the estimated motion while
   the support moves on; in ``held`` mode the objects stop being driven), lift.
4. Success: the target object (not another one) is ``lift_m`` up and held there for ``hold_s``.

Faults are counted and end the episode with a reason, never with a crash: ``no_grasps``,
``target_lost`` (after hovering and trying to re-acquire), ``ik_failure``, ``out_of_reach``,
``out_of_view``, ``timeout``, ``grasp_failed``, ``wrong_object``, ``plugin_error``.
Ground truth (segmentation, object poses) is used only by the judge, never shown to the tracker.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from tracking_zoo.errors import TrackingZooError
from tracking_zoo.geometry import invert_pose, rotation_angle
from tracking_zoo.gripper import centred_on_points, closing_region_mask
from tracking_zoo.grasps import GraspGroup

from . import frames
from .observation import Observation, camera_view, make_observation
from .pictures import EpisodeStrip, Panel
from .recording import EpisodeRecorder

#: Panda's largest opening (m).
PANDA_MAX_WIDTH = 0.08
#: Points this far above the support's top (m) count as objects when a grasp is centred.
SUPPORT_MARGIN_M = 0.005


@dataclass
class EpisodeStats:
    """Counters and timings of one episode (a row of ``episodes.csv`` with the identity columns)."""

    success: bool = False
    reason: str = ""
    object: str = ""
    object_switches: int = 0
    ticks: int = 0
    sim_s: float = 0.0
    detect_ms: list = field(default_factory=list)
    track_ms: list = field(default_factory=list)
    no_grasp_ticks: int = 0
    lost_ticks: int = 0
    reacquisitions: int = 0
    regrasps: int = 0  # out-of-reach targets replaced by the nearest reachable detection
    ik_failures: int = 0
    out_of_reach_ticks: int = 0
    out_of_view_ticks: int = 0
    time_to_execute_s: float = float("nan")
    close_err_m: float = float("nan")  # TCP to commanded grasp pose when the gripper closes
    finger_gap_m: float = float("nan")  # finger opening after closing (0: closed on nothing)
    lift_m: float = 0.0
    # Judge only: how far the target object moved on its support (m) while tracked (target chosen
    # -> last approach starts), during the approach (-> fingers start closing) and while closing,
    # and how far it had tipped (deg) when the fingers started closing.
    slide_track_m: float = float("nan")
    slide_approach_m: float = float("nan")
    slide_close_m: float = float("nan")
    tilt_deg: float = float("nan")
    # Judge only: the commanded grasp against the target grasp carried with its object to the
    # moment the fingers start closing (m): along the approach, closing and third axes of the grasp.
    grasp_err_approach_m: float = float("nan")
    grasp_err_closing_m: float = float("nan")
    grasp_err_side_m: float = float("nan")
    aborts: int = 0  # approaches called off (TCP too far from the grasp to close) and re-aligned
    latency_ms: list = field(default_factory=list)  # simulated time each perception's command acted
    cpu_ms: list = field(default_factory=list)  # process CPU time of each detect + track (wall / CPU: the machine's load)

    def row(self) -> dict:
        """Flat dict for the CSV (timings as means in ms)."""
        lists = ("detect_ms", "track_ms", "latency_ms", "cpu_ms")
        out = {k: v for k, v in self.__dict__.items() if k not in lists}
        for k in lists:
            out[k] = float(np.mean(getattr(self, k))) if getattr(self, k) else 0.0
        return out


class Episode:
    """One closed-loop episode on a reset environment (``env`` is the unwrapped MovingGraspEnv)."""

    def __init__(self, env: Any, cfg: Any, detector: Any, tracker: Any, object_names: list[str],
                 rng: np.random.Generator, recorder: EpisodeRecorder, strip: EpisodeStrip | None = None,
                 warmup: dict | None = None) -> None:
        self.env, self.cfg, self.detector, self.tracker = env, cfg, detector, tracker
        self.names = object_names
        self.rng = rng
        self.rec = recorder
        self.strip = strip
        # Shared by a run: the first detect and track are warm-up calls, untimed (as in tracking runs).
        self.warmup = {"detector": False, "tracker": False} if warmup is None else warmup
        # Objects stand on a support that keeps moving (physics) or stop when the gripper closes (held).
        self.support_moves = getattr(env, "motion_mode", "held") == "physics"
        self.floor = float(env.support_top()) if hasattr(env, "support_top") else 0.0
        self.stats = EpisodeStats()
        self.ctrl_dt = 1.0 / env.control_freq
        self.base = frames.sapien_pose_to_matrix(env.agent.robot.pose.p[0].numpy(), env.agent.robot.pose.q[0].numpy())
        self.base_inv = invert_pose(self.base)
        self.obj_ids = env.object_seg_ids()
        self.exclude = env.robot_seg_ids()
        c = np.asarray(cfg.workspace_centre, dtype=np.float64)
        r = float(cfg.workspace_radius_m)
        self.workspace = (np.array([c[0] - r, c[1] - r, -0.01]), np.array([c[0] + r, c[1] + r, 0.30]))
        self.gripper_open = 1.0
        self.command = self.tcp()
        self.ready_rot: np.ndarray | None = None
        self.start_on_support: np.ndarray | None = None
        self.target_in_object: np.ndarray | None = None
        self.k = 0

    # -- robot -------------------------------------------------------------------------------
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

    # -- perception --------------------------------------------------------------------------
    def observe(self, ready_pose: np.ndarray) -> Observation | None:
        obs = self.env.observe()
        return make_observation(obs, ready_pose, self.exclude, self.workspace, self.cfg.max_points, self.rng,
                                self.k, self.env.sim_time)

    def object_under(self, ob: Observation, grasp: GraspGroup) -> int:
        """Judge only: index of the object under ``grasp`` (majority in its closing region), -1 for none."""
        mask = closing_region_mask(ob.frame.points, grasp)[0]
        seg = ob.point_seg[mask]
        counts = [int(np.sum(seg == oid)) for oid in self.obj_ids]
        return int(np.argmax(counts)) if counts and max(counts) > 0 else -1

    def on_support(self, i: int) -> np.ndarray | None:
        """Judge only: (4, 4) pose of object ``i`` in the frame of its support, None for no object."""
        if i < 0:
            return None
        return invert_pose(self.env.support_pose()) @ self.env.object_poses()[i]

    def slide(self, before: np.ndarray | None, i: int) -> float:
        """Judge only: distance (m) object ``i`` moved on its support since pose ``before`` (nan: none)."""
        now = self.on_support(i)
        return float("nan") if before is None or now is None else float(np.linalg.norm(now[:3, 3] - before[:3, 3]))

    def judge_close(self, goal: np.ndarray, depth: float, i: int, at_approach: np.ndarray | None) -> np.ndarray | None:
        """Judge only, as the fingers start closing on the TCP pose ``goal`` (4, 4): the stats' slide
        during the approach, tilt and grasp errors of object ``i``; returns its pose on the support."""
        st, at_close = self.stats, self.on_support(i)
        st.slide_approach_m = self.slide(at_approach, i)
        if at_close is not None and self.start_on_support is not None:
            st.tilt_deg = float(np.rad2deg(np.arccos(np.clip(at_close[:3, 2] @ self.start_on_support[:3, 2], -1.0, 1.0))))
        if self.target_in_object is not None:
            truth = self.env.object_poses()[i] @ self.target_in_object
            e = truth[:3, :3].T @ (frames.tcp_to_grasp(goal, depth)[:3, 3] - truth[:3, 3])
            st.grasp_err_approach_m, st.grasp_err_closing_m, st.grasp_err_side_m = (float(v) for v in e)
        return at_close

    def centred(self, grasp: GraspGroup, ob: Observation) -> GraspGroup:
        """``grasp`` (one row, ready camera frame) centred between the fingers on the points of ``ob``
        above the support (within ``centre_reach_m`` along the pads): the executor's own correction
        of a grasp that is a little off its object, from the same perception; the tracker keeps its own."""
        above = ob.world_points[:, 2] > self.floor + SUPPORT_MARGIN_M
        return centred_on_points(ob.frame.points[above], grasp, reach=self.cfg.centre_reach_m) if above.any() else grasp

    # -- grasp geometry ----------------------------------------------------------------------
    def grasp_tcp(self, g: GraspGroup, ready_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(world grasp pose (4, 4), TCP pose (4, 4)) for a one-row group in the ready camera frame."""
        gw = ready_pose @ g.poses[0]
        # Of a grasp and its flip, keep the one nearer the current command (no needless wrist turn)
        # unless it is far from the ready orientation, the middle of the wrist joint's range.
        tcp = frames.grasp_to_tcp(gw, float(g.depths[0]), self.command[:3, :3])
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
        if np.linalg.norm(tcp[:2, 3] - self.base[:2, 3]) > self.cfg.max_reach_m:
            return "far"
        return ""

    def choose(self, grasps: GraspGroup, ready_pose: np.ndarray, near: np.ndarray | None = None) -> int:
        """Index of the best reachable grasp (highest score; nearest to ``near`` (3,) world if given), -1 if none."""
        best, best_key = -1, None
        for i in range(len(grasps)):
            gw, tcp = self.grasp_tcp(grasps[i], ready_pose)
            if self.reachable(gw, tcp, float(grasps.widths[i])):
                continue
            key = -float(grasps.scores[i]) if near is None else float(np.linalg.norm(gw[:3, 3] - near))
            if near is not None and key > self.cfg.reacquire_radius_m:
                continue
            if best_key is None or key < best_key:
                best, best_key = i, key
        return best

    # -- the episode -------------------------------------------------------------------------
    def run(self) -> EpisodeStats:
        """Run to an outcome; faults set ``stats.reason``."""
        st = self.stats
        try:
            self._run()
        except TrackingZooError as exc:
            st.success, st.reason = False, f"plugin_error: {exc}"[:200]
        st.sim_s = float(self.env.sim_time)
        self.rec.close()
        return st

    def _run(self) -> None:
        cfg, st, env = self.cfg, self.stats, self.env
        # Ready pose: above the workspace centre, pointing down, in the rest orientation.
        ready = self.tcp()
        ready[:3, 3] = [cfg.workspace_centre[0], cfg.workspace_centre[1], cfg.ready_height_m]
        self.command = self.tcp()
        if not self.move_to(ready, 1.0):
            st.reason = "ik_failure"
            st.ik_failures += 1
            return
        self.advance(0.5)
        ready_cam = self.observe_pose()
        self.ready_rot = ready[:3, :3].copy()
        t_start = env.sim_time

        # 1. First frame(s): detect until a reachable target appears.
        target = None
        while target is None:
            if env.sim_time - t_start > cfg.max_search_s:
                st.reason = "no_grasps" if st.no_grasp_ticks >= st.out_of_reach_ticks else "out_of_reach"
                return
            ob = self.observe(ready_cam)
            if ob is None:
                st.out_of_view_ticks += 1
                self.advance(cfg.tick_s)
                continue
            if self.warmup.get("detector", True):
                self.detector.detect(ob.frame)  # one-off first-call costs are no perception latency
                self.warmup["detector"] = False
            t0, c0 = time.perf_counter(), time.process_time()
            det = self.detector.detect(ob.frame)
            st.detect_ms.append(1e3 * (time.perf_counter() - t0))
            search_wait = self.wait_for(st.detect_ms[-1] / 1e3 if cfg.latency_clock == "wall" else time.process_time() - c0)
            if len(det.grasps) == 0:
                st.no_grasp_ticks += 1
            else:
                i = self.choose(det.grasps, ready_cam)
                if i < 0:
                    st.out_of_reach_ticks += 1
                else:
                    target = det.grasps[i].with_columns(track_ids=np.array([0]))
                    if self.warmup.get("tracker", True):
                        self.tracker.reset(ob.frame, det, target)  # untimed warm-up; the reset below starts afresh
                        self.tracker.update(ob.frame, det)
                        self.warmup["tracker"] = False
                    self.tracker.reset(ob.frame, det, target)
                    self.picture("detection", ob, target, ready_cam)
                    break
            self.picture("detection", ob, None)  # what the search saw, until a target is found
            self.rec.tick(self.k, env.sim_time, ob.image, ob.world_points, ob.frame.colors, None, self.tcp(), None, "search")
            self.k += 1
            self.advance(search_wait)
        target_obj = self.object_under(ob, target)
        self.start_on_support = self.on_support(target_obj)
        if target_obj >= 0:  # judge only: the target grasp in its object's frame
            self.target_in_object = invert_pose(env.object_poses()[target_obj]) @ (ready_cam @ target.poses[0])
        st.object = self.names[target_obj] if target_obj >= 0 else "none"
        was_on_target = target_obj >= 0
        tracked, tracked_t, vel = target, env.sim_time, np.zeros(3)
        last_grasp = target  # the last tracked grasp, where re-acquisition looks
        interval = cfg.tick_s if cfg.tick_mode == "fixed" else search_wait  # simulated time between perceptions
        last_seen = env.sim_time
        lost_since = None
        ik_fail_since = None
        reach_fail_since = None
        fresh = True  # a perception since the last called-off approach

        # 2. Track and align.
        while True:
            now = env.sim_time
            if now - t_start > cfg.max_tracking_s:
                st.reason = "timeout"
                return
            errors = None
            grasp_draw = None
            if tracked is not None:
                gw, tcp_seen = self.grasp_tcp(tracked, ready_cam)
                # With prediction, the grasp is carried along the estimated velocity to now (for the
                # execution test) and one tick further (for the command, which acts over the next tick).
                tcp_goal, tcp_lead = tcp_seen.copy(), tcp_seen.copy()
                if cfg.predict:
                    tcp_goal[:3, 3] += vel * (now - tracked_t)
                    tcp_lead[:3, 3] += vel * (now - tracked_t + interval + cfg.arm_lag_s)
                pre = frames.retreat(tcp_goal, cfg.pregrasp_back_m)
                why = self.reachable(gw, tcp_goal, float(tracked.widths[0]))
                grasp_draw = (gw, float(tracked.widths[0]), float(tracked.depths[0]))
                if why:
                    st.out_of_reach_ticks += 1
                    reach_fail_since = now if reach_fail_since is None else reach_fail_since
                    if now - reach_fail_since > cfg.fault_timeout_s:
                        st.reason = "out_of_reach"
                        return
                    goal = self.hover_pose()
                else:
                    reach_fail_since = None
                    goal = frames.retreat(tcp_lead, cfg.pregrasp_back_m)
                    errors = frames.pose_errors(self.tcp(), pre)
                    if (fresh and errors[0] < cfg.exec_xy_m and errors[1] < cfg.exec_dist_m
                            and errors[2] < np.deg2rad(cfg.exec_rot_deg)):
                        st.time_to_execute_s = float(now - t_start)
                        if self.execute(tracked, tracked_t, vel if cfg.predict else np.zeros(3), ready_cam, target_obj):
                            return
                        fresh = False  # called off: align again on the next perception
                        continue
            else:
                goal = self.hover_pose()
            ob = self.observe(ready_cam)
            self.rec.tick(self.k, now, ob.image if ob else None, ob.world_points if ob else None,
                          ob.frame.colors if ob else None, grasp_draw, self.tcp(), errors,
                          "align" if tracked is not None else "lost")
            self.k += 1
            st.ticks += 1
            # The command from the last perception acts until the next one is done: one tick, or
            # (measured mode) the time the next detect + track takes.
            command = self.limited(goal, interval)
            if not self.set_command(command):
                st.ik_failures += 1
                ik_fail_since = now if ik_fail_since is None else ik_fail_since
                if now - ik_fail_since > cfg.fault_timeout_s:
                    st.reason = "ik_failure"
                    return
            else:
                ik_fail_since = None
            # Perception of this tick.
            latency = 0.0
            new = None
            if ob is None:
                st.out_of_view_ticks += 1
            else:
                new, latency, det = self.perceive(ob)
                if (new is not None and reach_fail_since is not None and cfg.regrasp_after_s > 0
                        and now - reach_fail_since > cfg.regrasp_after_s):
                    # The tracked grasp has stayed out of the arm's reach: take the nearest reachable
                    # detection around it instead (the same part of the object, seen another way).
                    swap = self.retarget(ob, det, ready_cam, (ready_cam @ new.poses[0])[:3, 3])
                    if swap is not None:
                        new, reach_fail_since = swap, None
                        st.regrasps += 1
                if new is None and lost_since is not None and now - lost_since > cfg.reacquire_after_s:
                    # Re-acquire: the best reachable detection near where the target was last seen,
                    # carried along its estimated velocity since (it moved on while lost).
                    near = (ready_cam @ last_grasp.poses[0])[:3, 3].copy()
                    if cfg.reacquire_predict:
                        near[:2] += vel[:2] * (now - last_seen)
                    new = self.retarget(ob, det, ready_cam, near)
                    if new is not None:
                        st.reacquisitions += 1
            if new is not None and ob is not None and cfg.centre_reach_m > 0:
                new = self.centred(new, ob)
            # Judge: object switches (ground truth; never shown to the tracker).
            if new is not None and ob is not None:
                under = self.object_under(ob, new)
                if was_on_target and target_obj >= 0 and under != target_obj:
                    st.object_switches += 1
                was_on_target = under == target_obj
            # Simulated time runs on by the tick, or (measured mode) by the perception's measured latency.
            interval = self.wait_for(latency)
            st.latency_ms.append(1e3 * interval)
            self.advance(interval)
            t_obs = now
            if new is not None:
                if tracked is not None and t_obs > tracked_t:
                    v = (ready_cam[:3, :3] @ (new.translations[0] - tracked.translations[0])) / (t_obs - tracked_t)
                    vel = 0.5 * vel + 0.5 * v if np.linalg.norm(v) < cfg.max_object_speed_est_mps else vel
                tracked, tracked_t, last_grasp = new, t_obs, new
                last_seen, lost_since, fresh = t_obs, None, True
                self.picture("pre-grasp", ob, new, ready_cam)
            else:
                st.lost_ticks += 1
                tracked = None
                lost_since = t_obs if lost_since is None else lost_since
                if env.sim_time - last_seen > cfg.lost_timeout_s:
                    st.reason = "target_lost"
                    return

    def retarget(self, ob: Observation, det: Any, ready_cam: np.ndarray, near: np.ndarray) -> GraspGroup | None:
        """The reachable detection of ``det`` nearest ``near`` (3,) world, within ``reacquire_radius_m``,
        as the new target (track id 0; the tracker is reset on it); None when there is none."""
        i = self.choose(det.grasps, ready_cam, near=near)
        if i < 0:
            return None
        target = det.grasps[i].with_columns(track_ids=np.array([0]))
        self.tracker.reset(ob.frame, det, target)
        return target

    def perceive(self, ob: Observation) -> tuple[GraspGroup | None, float, Any]:
        """Detect and track on ``ob``: (the target's row or None, the latency in s on the
        configured clock, the detections); the timings go to the stats."""
        st = self.stats
        t0, c0 = time.perf_counter(), time.process_time()
        det = self.detector.detect(ob.frame)
        t1 = time.perf_counter()
        if len(det.grasps) == 0:
            st.no_grasp_ticks += 1
        out = self.tracker.update(ob.frame, det)
        t2 = time.perf_counter()
        st.cpu_ms.append(1e3 * (time.process_time() - c0))
        st.detect_ms.append(1e3 * (t1 - t0))
        st.track_ms.append(1e3 * (t2 - t1))
        latency = t2 - t0 if self.cfg.latency_clock == "wall" else st.cpu_ms[-1] / 1e3
        sel = np.nonzero(out.track_ids == 0)[0]
        return (out[int(sel[0])] if sel.size else None), latency, det

    def wait_for(self, latency: float) -> float:
        """Simulated seconds the last command acts while a perception runs: ``tick_s`` (fixed), or
        ``latency`` (wall s, measured) rounded up to whole control steps."""
        if self.cfg.tick_mode == "fixed":
            return float(self.cfg.tick_s)
        return max(self.ctrl_dt, math.ceil(latency / self.ctrl_dt - 1e-9) * self.ctrl_dt)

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

    def follow(self, goal: np.ndarray, seconds: float, velocity: np.ndarray, lead: np.ndarray) -> None:
        """Carry ``goal`` (4, 4, in place) along ``velocity`` (3,) m/s for ``seconds``, commanding it shifted by ``lead`` (3,)."""
        for _ in range(max(1, int(round(seconds / self.ctrl_dt)))):
            goal[:3, 3] += velocity * self.ctrl_dt
            pose = goal.copy()
            pose[:3, 3] += lead
            self.set_command(pose)
            self.env.advance(None, 1)

    def observe_pose(self) -> np.ndarray:
        """World-from-camera (OpenCV) of the wrist camera now (the ready pose when called there)."""
        from .observation import camera_pose_cv

        return camera_pose_cv(self.env.observe())

    def hover_pose(self) -> np.ndarray:
        """Where to wait when the target is lost or out of reach: up by ``hover_up_m`` (capped at the ready height)."""
        pose = self.command.copy()
        pose[2, 3] = min(self.cfg.ready_height_m, pose[2, 3] + self.cfg.hover_up_m)
        return pose

    def execute(self, tracked: GraspGroup, tracked_t: float, vel: np.ndarray, ready_cam: np.ndarray,
                target_obj: int) -> bool:
        """Approach, close, lift, hold the grasp ``tracked`` (one row, ready camera frame, seen at
        ``tracked_t``, moving at ``vel`` (3,) m/s); sets the outcome. False: called off before
        closing (the TCP did not get within ``abort_close_m`` of the grasp; at most ``max_aborts``
        times), backed off to the pre-grasp and hover height, no outcome set."""
        cfg, st, env = self.cfg, self.stats, self.env
        width, depth = float(tracked.widths[0]), float(tracked.depths[0])
        follow = vel.copy()
        follow[2] = 0.0
        # The arm's position loop lags a moving goal; the commands lead it by arm_lag_s along the motion.
        lead = follow * cfg.arm_lag_s
        st.slide_track_m = self.slide(self.start_on_support, target_obj)
        at_approach = self.on_support(target_obj)
        goal = self.grasp_tcp(tracked, ready_cam)[1]
        goal[:3, 3] += follow * (env.sim_time - tracked_t)
        goal[2, 3] = max(goal[2, 3], self.floor + cfg.min_tcp_height_m)
        # The pre-grasp was aimed at "now + one tick"; the approach carries on along the estimated motion.
        led = goal.copy()
        led[:3, 3] += lead
        if not self.move_to(led, cfg.approach_s, follow=follow):
            st.ik_failures += 1
        goal[:3, 3] += follow * cfg.approach_s
        # Keep following until the TCP has caught up with the (moving) grasp pose, then close.
        t_settle = env.sim_time + cfg.settle_s
        while env.sim_time < t_settle:
            if frames.pose_errors(self.tcp(), goal)[1] < cfg.settle_tol_m:
                break
            self.follow(goal, self.ctrl_dt, follow, lead)
        st.close_err_m = frames.pose_errors(self.tcp(), goal)[1]
        if 0 < cfg.abort_close_m < st.close_err_m and st.aborts < cfg.max_aborts:
            st.aborts += 1
            back = frames.retreat(goal, cfg.pregrasp_back_m)
            back[2, 3] += cfg.hover_up_m
            self.move_to(back, cfg.approach_s, follow=follow)
            return False
        at_close = self.judge_close(goal, depth, target_obj, at_approach)
        env.release()  # held mode: the objects stop when the gripper closes
        self.gripper_open = -1.0
        if self.support_moves:
            # The support moves on under the closing fingers: keep following it.
            self.follow(goal, cfg.close_s, follow, lead)
        else:
            self.set_command(self.command)
            self.advance(cfg.close_s)
        self.picture("close", None, goal, depth=depth, width=width)
        st.slide_close_m = self.slide(at_close, target_obj)
        st.finger_gap_m = float(env.agent.robot.get_qpos()[0, -2:].sum())
        z0 = env.object_poses()[:, 2, 3].copy()
        up = self.command.copy()
        up[2, 3] += cfg.lift_m + 0.03
        # On a moving support the hand moves on with it while lifting, so the support does not drag
        # the object's underside out of the fingers.
        if not self.move_to(up, cfg.lift_s, follow=follow if self.support_moves else None):
            st.ik_failures += 1
        held_from = None
        lifted = np.zeros(len(z0), dtype=bool)
        t_end = env.sim_time + cfg.hold_s + 1.0
        while env.sim_time < t_end:
            self.advance(0.1)
            rise = env.object_poses()[:, 2, 3] - z0
            lifted = rise >= cfg.lift_m
            if target_obj >= 0 and lifted[target_obj]:
                held_from = env.sim_time if held_from is None else held_from
                if env.sim_time - held_from >= cfg.hold_s:
                    break
            else:
                held_from = None
        self.picture("lift", None, self.command, depth=depth, width=width)
        rise = env.object_poses()[:, 2, 3] - z0
        st.lift_m = float(rise[target_obj]) if target_obj >= 0 else float(rise.max(initial=0.0))
        if target_obj >= 0 and held_from is not None and env.sim_time - held_from >= cfg.hold_s - 1e-6:
            st.success, st.reason = True, "success"
        elif lifted.any():
            st.reason = "wrong_object"
        else:
            st.reason = "grasp_failed"
        return True
