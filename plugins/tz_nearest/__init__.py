"""The ``nearest`` tracker: per target, the detection nearest to its previous output."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import tracking_zoo as tz
from tracking_zoo.geometry import pairwise_grasp_cost


class NearestTracker(tz.Tracker):
    """Heuristic baseline of the paper (its "Nearest" row).

    Inputs
        The frame's detected grasps only (no points, no features).
    State kept
        Each target's last output grasp (the reference at the start).
    Per frame
        For each target, the detection with the smallest matching cost
        ``dt / 3 cm + dR / 30 deg`` (flip-symmetric dR) to the target's previous
        output becomes its output, with the target's track id; several targets
        may pick the same detection.
    Failure modes
        Lost (no output) when the nearest detection costs more than
        ``max_cost`` or there are no detections; the previous output stays the
        anchor and the target is picked up again when a detection comes close.
        Jumps to a neighbouring object's grasp when it is nearer, which is the
        weakness the paper reports.
    Cost per frame
        O(K x M) distances (K targets, M detections): well under a millisecond.

    ``max_cost`` is chosen on the ``val`` split (see ``defaults.yaml`` beside this module).
    """

    name = "nearest"
    summary_keys = ()

    @dataclass
    class Config:
        #: declare a target lost when its nearest detection costs more than this
        #: (cost = dt / 3 cm + dR / 30 deg; 2.0 = both at the "same grasp" limit).
        max_cost: float = 1.0

    def reset(self, frame: tz.Frame, detections: tz.Detections, targets: tz.GraspGroup) -> None:
        """Remember the targets as the previous outputs."""
        self._prev = targets

    def update(self, frame: tz.Frame, detections: tz.Detections) -> tz.GraspGroup:
        """One detection per target (its nearest), or nothing for a lost target."""
        det = detections.grasps
        if len(det) == 0 or len(self._prev) == 0:
            return tz.GraspGroup.empty()
        cost = pairwise_grasp_cost(
            self._prev.translations, self._prev.rotation_matrices, det.translations, det.rotation_matrices
        )  # (K, M)
        best = np.argmin(cost, axis=1)
        ok = cost[np.arange(len(best)), best] <= self.cfg.max_cost
        picked = det[best].with_columns(track_ids=self._prev.track_ids)
        # The anchor moves only for found targets; lost ones keep their last output.
        arr = self._prev.array.copy()
        arr[ok] = picked.array[ok]
        self._prev = tz.GraspGroup(arr, self._prev.track_ids)
        return picked[np.nonzero(ok)[0]]


@tz.hookimpl
def register_trackers(register):
    register(NearestTracker)
