"""The search phase: detect on the first frames until a reachable grasp appears, the target."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracking_zoo.grasps import GraspGroup
from tracking_zoo.interfaces import Detections

from .observation import Observation
from .parts import EpisodeParts


@dataclass(frozen=True, eq=False)
class Found:
    """The search's outcome: the observation ``ob`` the target was chosen in, the ``target`` (one
    row, track id 0, ready camera frame) and the simulated seconds its detection took (``wait``)."""

    ob: Observation
    target: GraspGroup
    wait: float


def search(p: EpisodeParts, ready_cam: np.ndarray, t_start: float) -> Found | None:
    """Detect on each frame from the ready pose (camera ``ready_cam`` (4, 4)) until one holds a
    reachable grasp, the target the tracker is reset on; None after ``max_search_s`` from
    ``t_start`` (the reason set: ``no_grasps`` or ``out_of_reach``)."""
    cfg, st, env = p.cfg, p.stats, p.env
    while True:
        if env.sim_time - t_start > cfg.max_search_s:
            st.reason = "no_grasps" if st.no_grasp_ticks >= st.out_of_reach_ticks else "out_of_reach"
            return None
        ob = p.eyes.observe(ready_cam)
        if ob is None:
            st.out_of_view_ticks += 1
            p.arm.advance(cfg.tick_s)
            continue
        det, wait = p.eyes.search_detect(ob)
        target = None if det is None else target_among(p, ob, det, ready_cam)
        if target is not None:
            p.picture("detection", ob, target, ready_cam)
            return Found(ob, target, wait)
        p.picture("detection", ob, None)  # what the search saw, until a target is found
        p.eyes.log_tick(env.sim_time, ob, None, p.arm.tcp(), None, "search")
        p.arm.advance(wait)


def target_among(p: EpisodeParts, ob: Observation, det: Detections, ready_cam: np.ndarray) -> GraspGroup | None:
    """The best reachable detection of ``det`` on an object (:meth:`Perception.on_objects`) as the
    target (track id 0), the tracker reset on it; None (counted in the stats) when there is no
    detection, none is reachable or the tracker's output is rejected."""
    if len(det.grasps) == 0:
        p.stats.no_grasp_ticks += 1
        return None
    i = p.reach.choose(det.grasps, ready_cam, allowed=p.eyes.on_objects(det.grasps, ob))
    if i < 0:
        p.stats.out_of_reach_ticks += 1
        return None
    target = det.grasps[i].with_columns(track_ids=np.array([0]))
    return target if p.eyes.start_tracking(ob, det, target) else None
