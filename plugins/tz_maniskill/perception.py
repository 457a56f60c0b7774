"""The episode's perception: the wrist camera's observation, the detector and the tracker on it,
timed on the configured clock; a frame whose plugin output fails validation is dropped, counted
in the episode's stats, and the loop goes on."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from tracking_zoo.errors import InputError
from tracking_zoo.gripper import centred_on_points, closing_region_mask
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.interfaces import Detections

from .observation import Observation, make_observation
from .reach import Reach
from .recording import EpisodeRecorder
from .stats import EpisodeStats

#: Points this far above the support's top (m) count as objects when a grasp is centred.
SUPPORT_MARGIN_M = 0.005


class Perception:
    """Detect and track on the wrist camera of ``env`` (the unwrapped MovingGraspEnv), counting into
    ``stats`` and logging each tick to ``recorder``; ``warmup`` (shared by a run) marks the first
    detect and track as untimed warm-up calls, as in tracking runs. ``k`` counts the ticks."""

    def __init__(self, env: Any, cfg: Any, detector: Any, tracker: Any, reach: Reach, stats: EpisodeStats,
                 rng: np.random.Generator, recorder: EpisodeRecorder, warmup: dict) -> None:
        self.env, self.cfg, self.detector, self.tracker = env, cfg, detector, tracker
        self.reach, self.stats, self.rng, self.rec, self.warmup = reach, stats, rng, recorder, warmup
        self.exclude = env.robot_seg_ids()
        c = np.asarray(cfg.workspace_centre, dtype=np.float64)
        r = float(cfg.workspace_radius_m)
        self.workspace = (np.array([c[0] - r, c[1] - r, -0.01]), np.array([c[0] + r, c[1] + r, 0.30]))
        self.ctrl_dt = 1.0 / env.control_freq
        self.k = 0

    def observe(self, ready_pose: np.ndarray, around: np.ndarray | None = None) -> Observation | None:
        """This tick's observation in the ready camera frame ``ready_pose`` (4, 4); None: nothing in view.
        ``around`` (3,) world: only the workspace within ``crop_m`` of it in x and y (``crop_m`` 0: all of it)."""
        obs = self.env.observe()
        lo, hi = self.workspace
        if around is not None and self.cfg.crop_m > 0:
            r = float(self.cfg.crop_m)
            lo, hi = lo.copy(), hi.copy()
            lo[:2] = np.maximum(lo[:2], np.asarray(around[:2]) - r)
            hi[:2] = np.minimum(hi[:2], np.asarray(around[:2]) + r)
        return make_observation(obs, ready_pose, self.exclude, (lo, hi), self.cfg.max_points, self.rng,
                                self.k, self.env.sim_time)

    def log_tick(self, now: float, ob: Observation | None, grasp: tuple[np.ndarray, float, float] | None,
                 tcp: np.ndarray, errors: tuple[float, float, float] | None, phase: str) -> None:
        """Log tick ``k`` to the recording (grasp: world pose (4, 4), width, depth) and count it."""
        self.rec.tick(self.k, now, ob.image if ob else None, ob.world_points if ob else None,
                      ob.frame.colors if ob else None, grasp, tcp, errors, phase)
        self.k += 1

    def search_detect(self, ob: Observation) -> tuple[Detections | None, float]:
        """Detect on ``ob`` while searching for a target: (the detections, None when rejected; the
        simulated seconds the detection takes, :meth:`wait_for`)."""
        st = self.stats
        if self.warmup.get("detector", True):
            self.warmup["detector"] = False
            try:
                self.detector.detect(ob.frame)  # one-off first-call costs are no perception latency
            except InputError as exc:
                st.reject("detector", exc)
                return None, self.wait_for(0.0)
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            det = self.detector.detect(ob.frame)
        except InputError as exc:
            det = None
            st.reject("detector", exc)
        elapsed = time.perf_counter() - t0
        if det is not None:
            st.detect_ms.append(1e3 * elapsed)
        return det, self.wait_for(elapsed if self.cfg.latency_clock == "wall" else time.process_time() - c0)

    def start_tracking(self, ob: Observation, det: Detections, target: GraspGroup) -> bool:
        """Reset the tracker on ``target`` (one row, track id 0) among ``det``; the run's first reset
        and update are untimed warm-up calls. False when the tracker's output is rejected."""
        try:
            if self.warmup.get("tracker", True):
                self.tracker.reset(ob.frame, det, target)  # untimed warm-up; the reset below starts afresh
                self.tracker.update(ob.frame, det)
                self.warmup["tracker"] = False
            self.tracker.reset(ob.frame, det, target)
        except InputError as exc:
            self.stats.reject("tracker", exc)
            return False
        return True

    def perceive(self, ob: Observation) -> tuple[GraspGroup | None, float, Detections | None]:
        """Detect and track on ``ob``: (the target's row or None, the latency in s on the configured
        clock, the detections or None when rejected); the timings go to the stats."""
        st = self.stats
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            det = self.detector.detect(ob.frame)
        except InputError as exc:
            st.reject("detector", exc)
            return None, self.latency(t0, c0), None
        t1 = time.perf_counter()
        if len(det.grasps) == 0:
            st.no_grasp_ticks += 1
        try:
            out = self.tracker.update(ob.frame, det)
        except InputError as exc:
            st.reject("tracker", exc)
            return None, self.latency(t0, c0), None
        t2 = time.perf_counter()
        st.cpu_ms.append(1e3 * (time.process_time() - c0))
        st.detect_ms.append(1e3 * (t1 - t0))
        st.track_ms.append(1e3 * (t2 - t1))
        latency = t2 - t0 if self.cfg.latency_clock == "wall" else st.cpu_ms[-1] / 1e3
        sel = np.nonzero(out.track_ids == 0)[0]
        return (out[int(sel[0])] if sel.size else None), latency, det

    def latency(self, t0: float, c0: float) -> float:
        """Seconds since ``t0`` (wall) or ``c0`` (process CPU time), on the configured clock."""
        return time.perf_counter() - t0 if self.cfg.latency_clock == "wall" else time.process_time() - c0

    def above_support(self, ob: Observation) -> np.ndarray:
        """(N,) bool: the points of ``ob`` more than ``SUPPORT_MARGIN_M`` above the support's top (objects)."""
        return ob.world_points[:, 2] > self.reach.floor + SUPPORT_MARGIN_M

    def on_objects(self, grasps: GraspGroup, ob: Observation) -> np.ndarray | None:
        """(M,) bool: which of ``grasps`` (ready camera frame) have at least ``target_min_points``
        points of ``ob`` above the support between their fingers; None when that test is off (0)."""
        if self.cfg.target_min_points <= 0:
            return None
        above = self.above_support(ob)
        if not above.any():
            return np.zeros(len(grasps), dtype=bool)
        return closing_region_mask(ob.frame.points[above], grasps).sum(axis=1) >= self.cfg.target_min_points

    def retarget(self, ob: Observation, det: Detections, ready_cam: np.ndarray, near: np.ndarray) -> GraspGroup | None:
        """The reachable detection of ``det`` nearest ``near`` (3,) world, within ``reacquire_radius_m``
        and on an object (:meth:`on_objects`), as the new target (track id 0; the tracker is reset on
        it); None when there is none."""
        i = self.reach.choose(det.grasps, ready_cam, near=near, allowed=self.on_objects(det.grasps, ob))
        if i < 0:
            return None
        target = det.grasps[i].with_columns(track_ids=np.array([0]))
        try:
            self.tracker.reset(ob.frame, det, target)
        except InputError as exc:
            self.stats.reject("tracker", exc)
            return None
        return target

    def centred(self, grasp: GraspGroup, ob: Observation) -> GraspGroup:
        """``grasp`` (one row, ready camera frame) centred between the fingers on the points of ``ob``
        above the support (within ``centre_reach_m`` along the pads): the executor's own correction
        of a grasp that is a little off its object, from the same perception; the tracker keeps its own."""
        above = self.above_support(ob)
        return centred_on_points(ob.frame.points[above], grasp, reach=self.cfg.centre_reach_m) if above.any() else grasp

    def wait_for(self, latency: float) -> float:
        """Simulated seconds the last command acts while a perception runs: ``tick_s`` (fixed), or
        ``latency`` (s on the configured clock, measured) rounded up to whole control steps."""
        if self.cfg.tick_mode == "fixed":
            return float(self.cfg.tick_s)
        return max(self.ctrl_dt, math.ceil(latency / self.ctrl_dt - 1e-9) * self.ctrl_dt)
