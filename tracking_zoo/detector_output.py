"""What the core does to every detector's output, whichever plugin made it.

:func:`tracking_zoo.config.build` hands each detector it builds a :class:`DetectorOutput` as its
``detect``; every caller of the core (``tz run``, ``tz detect``, ``tz track``, ``tz bench``, the
executor) builds detectors that way, so third-party detectors get the same treatment:

* the plugin's ``detect`` runs inside :func:`tracking_zoo.grasps.repairing_rotations`, so
  rotations off SO(3) by float round-off are projected onto the nearest rotations instead of
  ending the run;
* grasps scoring below ``detector.min_score`` are dropped, with their seed features (0 keeps all).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .grasps import repairing_rotations
from .interfaces import Detections

#: The detector key every detector understands, handled here rather than by the plugin.
MIN_SCORE = "min_score"


def keep_scoring(detections: Detections, min_score: float) -> Detections:
    """``detections`` without the grasps scoring below ``min_score`` (and their seed features);
    ``min_score`` 0 keeps all, order kept."""
    if min_score <= 0:
        return detections
    keep = np.nonzero(detections.grasps.scores >= min_score)[0]
    if len(keep) == len(detections.grasps):
        return detections
    feats = detections.seed_features
    return Detections(detections.grasps[keep], None if feats is None else np.asarray(feats)[keep],
                      detections.global_feature)


class DetectorOutput:
    """A detector's ``detect`` with the core's treatment (module docstring).

    ``last_count``: grasps the plugin returned on the last call, before the score floor.
    """

    def __init__(self, detect: Any, min_score: float) -> None:
        self.plugin_detect = detect
        self.min_score = float(min_score)
        self.last_count: int | None = None

    def __call__(self, frame: Any) -> Detections:
        with repairing_rotations():
            dets = self.plugin_detect(frame)
        if isinstance(dets, Detections):
            self.last_count = len(dets.grasps)
            dets = keep_scoring(dets, self.min_score)
        return dets


def attach(detector: Any, min_score: float) -> Any:
    """Give ``detector`` (a built plugin) the core's ``detect`` (:class:`DetectorOutput`); returns it."""
    detector.detect = DetectorOutput(detector.detect, min_score)
    return detector


def before_floor(detector: Any) -> int | None:
    """Grasps the plugin returned on the last call of a detector from :func:`attach`, before the floor."""
    out = getattr(detector, "detect", None)
    return out.last_count if isinstance(out, DetectorOutput) else None
