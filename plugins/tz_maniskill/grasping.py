"""The grasp itself, once the TCP is aligned on the pre-grasp pose: approach, close and lift, judge."""

from __future__ import annotations

import numpy as np

from tracking_zoo.grasps import GraspGroup

from . import frames
from .parts import EpisodeParts


def execute(p: EpisodeParts, tracked: GraspGroup, tracked_t: float, vel: np.ndarray, ready_cam: np.ndarray) -> bool:
    """Approach, close, lift and judge the grasp ``tracked`` (one row, ready camera frame
    ``ready_cam`` (4, 4), seen at ``tracked_t``, moving at ``vel`` (3,) m/s); sets the outcome.
    False: called off before closing (:func:`approach`), no outcome set."""
    width, depth = float(tracked.widths[0]), float(tracked.depths[0])
    follow = vel.copy()
    follow[2] = 0.0
    # The arm's position loop lags a moving goal; the commands lead it by arm_lag_s along the motion.
    lead = follow * p.cfg.arm_lag_s
    approached = approach(p, tracked, tracked_t, follow, lead, ready_cam)
    if approached is None:
        return False
    goal, at_approach = approached
    z0 = close_and_lift(p, goal, at_approach, follow, lead, depth, width)
    judge(p, z0, depth, width)
    return True


def approach(p: EpisodeParts, tracked: GraspGroup, tracked_t: float, follow: np.ndarray, lead: np.ndarray,
             ready_cam: np.ndarray) -> tuple[np.ndarray, np.ndarray | None] | None:
    """Move onto the grasp along the estimated motion ``follow`` (3,) m/s, commands led by ``lead``
    (3,), and follow until the TCP has caught up. Returns (the TCP goal (4, 4) to close on, the
    target's pose on its support as the approach started); None when called off (the TCP did not
    get within ``abort_close_m`` of the grasp; however often, as a close that far off fails): backed
    off to the pre-grasp and hover height."""
    cfg, st, env, arm = p.cfg, p.stats, p.env, p.arm
    st.slide_track_m = p.judge.slide(p.judge.start_on_support, p.judge.target)
    p.judge.motion_error(follow)
    at_approach = p.judge.on_support(p.judge.target)
    goal = p.reach.grasp_tcp(tracked, ready_cam)[1]
    goal[:3, 3] += follow * (env.sim_time - tracked_t)
    goal[2, 3] = max(goal[2, 3], p.reach.floor + cfg.min_tcp_height_m)
    # The pre-grasp was aimed at "now + one tick"; the approach carries on along the estimated motion.
    led = goal.copy()
    led[:3, 3] += lead
    if not arm.move_to(led, cfg.approach_s, follow=follow):
        st.ik_failures += 1
    goal[:3, 3] += follow * cfg.approach_s
    # Keep following until the TCP has caught up with the (moving) grasp pose, then close.
    t_settle = env.sim_time + cfg.settle_s
    while env.sim_time < t_settle:
        if frames.pose_errors(arm.tcp(), goal)[1] < cfg.settle_tol_m:
            break
        arm.follow(goal, arm.ctrl_dt, follow, lead)
    st.close_err_m = frames.pose_errors(arm.tcp(), goal)[1]
    if 0 < cfg.abort_close_m < st.close_err_m:
        st.aborts += 1
        on_object, on_tray, on_neighbour = p.judge.fingers_pressed_on()
        st.aborts_on_object += int(on_object)
        st.aborts_on_tray += int(on_tray)
        st.aborts_on_neighbour += int(on_neighbour)
        back = frames.retreat(goal, cfg.pregrasp_back_m)
        back[2, 3] += cfg.hover_up_m
        arm.move_to(back, cfg.approach_s, follow=follow)
        return None
    return goal, at_approach


def close_and_lift(p: EpisodeParts, goal: np.ndarray, at_approach: np.ndarray | None, follow: np.ndarray,
                   lead: np.ndarray, depth: float, width: float) -> np.ndarray:
    """Close the gripper on the TCP pose ``goal`` (4, 4; following a moving support) and lift;
    returns every object's height (K,) before the lift."""
    cfg, st, env, arm = p.cfg, p.stats, p.env, p.arm
    at_close = p.judge.at_close(goal, depth, width, at_approach)
    env.release()  # held mode: the objects stop when the gripper closes
    arm.gripper_open = -1.0
    if p.support_moves:
        # The support moves on under the closing fingers: keep following it.
        arm.follow(goal, cfg.close_s, follow, lead)
    else:
        arm.set_command(arm.command)
        arm.advance(cfg.close_s)
    p.picture("close", None, goal, depth=depth, width=width)
    st.slide_close_m = p.judge.slide(at_close, p.judge.target)
    st.finger_gap_m = float(env.agent.robot.get_qpos()[0, -2:].sum())
    z0 = p.judge.heights()
    up = arm.command.copy()
    up[2, 3] += cfg.lift_m + 0.03
    # On a moving support the hand moves on with it while lifting, so the support does not drag
    # the object's underside out of the fingers.
    if not arm.move_to(up, cfg.lift_s, follow=follow if p.support_moves else None):
        st.ik_failures += 1
    return z0


def judge(p: EpisodeParts, z0: np.ndarray, depth: float, width: float) -> None:
    """Hold up to ``hold_s`` + 1 s and set the outcome: success when the target stayed ``lift_m``
    above its height in ``z0`` (K,) for ``hold_s``."""
    cfg, env = p.cfg, p.env
    held_from = None
    lifted = np.zeros(len(z0), dtype=bool)
    t_end = env.sim_time + cfg.hold_s + 1.0
    while env.sim_time < t_end:
        p.arm.advance(0.1)
        lifted, target_up = p.judge.lifted(z0, cfg.lift_m)
        if target_up:
            held_from = env.sim_time if held_from is None else held_from
            if env.sim_time - held_from >= cfg.hold_s:
                break
        else:
            held_from = None
    p.picture("lift", None, p.arm.command, depth=depth, width=width)
    p.judge.outcome(z0, held_from is not None and env.sim_time - held_from >= cfg.hold_s - 1e-6, lifted)
