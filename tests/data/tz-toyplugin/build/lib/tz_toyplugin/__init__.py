"""A third-party tracker plugin: outputs each target where it was shown (a constant-pose baseline)."""

from dataclasses import dataclass

import tracking_zoo as tz


class ToyStillTracker(tz.Tracker):
    """Inputs: the targets. State kept: the targets. Failure modes: any motion. Cost per frame: none."""

    name = "toy_still"

    @dataclass
    class Config:
        pass

    def reset(self, frame, detections, targets):
        self.targets = targets

    def update(self, frame, detections):
        return self.targets


@tz.hookimpl
def register_trackers(register):
    register(ToyStillTracker)
