"""The counters and timings of one executor episode: a row of ``episodes.csv``."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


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
    # When the target was first lost: simulated s after the search started, and how many perceptions had
    # tracked it before (nan: never lost).
    first_lost_s: float = float("nan")
    tracked_before_lost: float = float("nan")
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
    grasp_err_rot_deg: float = float("nan")  # and the angle between them (deg), flip-symmetric
    # Judge only: the estimated motion the approach follows against the target's true velocity (m/s, horizontal).
    vel_err_mps: float = float("nan")
    # Judge only: whether the fingers closed on the target object (the commanded grasp against the
    # objects' shapes at their true poses; None: they never closed) and on which ("name#k", k its place in the
    # scene; "none": on nothing).
    on_target_at_close: bool | None = None
    object_at_close: str = ""
    # Judge only: the nearest another object's centre came to the target's (m) from the target's
    # choice until the fingers closed (nan: a single object).
    neighbour_min_m: float = float("nan")
    aborts: int = 0  # approaches called off (TCP too far from the grasp to close) and re-aligned
    # Judge only: of those, the ones that ended with a finger pressing (> 1 N) on an object / on the
    # tray / on an object other than the target.
    aborts_on_object: int = 0
    aborts_on_tray: int = 0
    aborts_on_neighbour: int = 0
    latency_ms: list = field(default_factory=list)  # simulated time each perception's command acted
    cpu_ms: list = field(default_factory=list)  # process CPU time of each detect + track (wall / CPU: the machine's load)
    # Perceptions whose detector or tracker output failed validation (NaN, a rotation that is not
    # orthonormal, ...): the frame is dropped and the loop goes on; the first one's message.
    rejected_frames: int = 0
    rejected: str = ""

    def reject(self, what: str, exc: Exception) -> None:
        """Count a perception dropped because the ``what`` (detector, tracker) output failed validation."""
        self.rejected_frames += 1
        self.rejected = self.rejected or f"{what}: {exc}"[:200]

    def row(self) -> dict:
        """Flat dict for the CSV (timings as means in ms)."""
        lists = ("detect_ms", "track_ms", "latency_ms", "cpu_ms")
        out = {k: v for k, v in self.__dict__.items() if k not in lists}
        for k in lists:
            out[k] = float(np.mean(getattr(self, k))) if getattr(self, k) else 0.0
        return out
