"""tz-example: a tracker that follows each target to the nearest detection.

Registered under the entry-point group ``tracking_zoo`` as ``example`` (see pyproject.toml); its
defaults are ``defaults.yaml`` beside this module.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

import tracking_zoo as tz


class ExampleTracker(tz.Tracker):
    """Follows each target to the detection nearest its last output.

    Inputs: each frame's detections. State kept: the last output of each target.
    Failure modes: loses a target that moves more than ``max_jump_m`` between frames; jumps to a
    neighbouring grasp closer than that. Cost per frame: O(K x M) distances.
    """

    name: ClassVar[str] = "example"
    summary_keys: ClassVar[tuple[str, ...]] = ("max_jump_m",)

    @dataclass
    class Config:
        max_jump_m: float = 0.02  # m: a target is lost in a frame with no detection this close

    def reset(self, frame: tz.Frame, detections: tz.Detections, targets: tz.GraspGroup) -> None:
        """Start from ``targets``; called for each sequence, and once more as the runner's warm-up."""
        self.last = targets

    def update(self, frame: tz.Frame, detections: tz.Detections) -> tz.GraspGroup:
        """One grasp per target with a detection within ``max_jump_m``; the others are left out."""
        dets = detections.grasps
        if len(dets) == 0 or len(self.last) == 0:
            return tz.GraspGroup.empty()
        dist = np.linalg.norm(self.last.translations[:, None] - dets.translations[None], axis=-1)  # (K, M)
        best = dist.argmin(axis=1)
        found = dist[np.arange(len(best)), best] <= self.cfg.max_jump_m
        kept = self.last.array.copy()
        kept[found] = dets.array[best[found]]
        self.last = tz.GraspGroup(kept, self.last.track_ids)
        return self.last[found]


@tz.hookimpl
def register_trackers(register):
    """Register this package's tracker."""
    register(ExampleTracker)
