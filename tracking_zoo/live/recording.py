"""``recording.rrd`` of ``tz detect`` and ``tz track`` (rerun; timeline ``frame``).

Entities: ``/live/cloud`` (points with colours, subsampled), ``/live/detections`` (``tz detect``:
the best grasps, coloured by score, labelled by rank), ``/live/targets`` (frame 0, grey),
``/live/tracked`` (orange, labelled by track id), ``/metrics/<name>`` (per-frame latency in ms).
Grippers are drawn as outlines (:func:`tracking_zoo.eval.recording.gripper_strips`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..eval.recording import COLORS, Recorder, gripper_strips
from ..frames import Frame
from ..grasps import GraspGroup

ROOT = "/live"


def score_colors(scores: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 colours of scores (N,): viridis over their range (best = yellow)."""
    from matplotlib import colormaps

    s = np.asarray(scores, dtype=np.float64)
    span = s.max() - s.min() if len(s) else 0.0
    u = (s - s.min()) / span if span > 0 else np.ones_like(s)
    return (colormaps["viridis"](u)[:, :3] * 255).astype(np.uint8)


class LiveRecorder(Recorder):
    """A recording of frames and their grasps; :meth:`close` moves it into place."""

    def __init__(self, path: Path, max_points: int = 20000, seed: int = 0) -> None:
        super().__init__(path, application_id="tracking_zoo_live", max_points=max_points, seed=seed)

    def _strips(self, entity: str, grasps: GraspGroup, colors, labels: list[str]) -> None:
        strips = gripper_strips(grasps)
        self.rec.log(entity, self._rr.LineStrips3D(strips, colors=[c for c in colors for _ in range(2)],
                                                   labels=[lab for lab in labels for _ in range(2)] or None))

    def cloud(self, frame: Frame) -> None:
        """Log a frame's cloud at its frame number."""
        self.rec.set_time("frame", sequence=frame.index)
        self._cloud(f"{ROOT}/cloud", frame.points, frame.colors)

    def detections(self, grasps: GraspGroup) -> None:
        """Log detected grasps (best first), coloured by score, labelled by rank."""
        self._strips(f"{ROOT}/detections", grasps, score_colors(grasps.scores), [str(i) for i in range(len(grasps))])

    def tracked(self, grasps: GraspGroup, targets: bool = False) -> None:
        """Log tracked grasps (or, with ``targets``, the targets) labelled by track id."""
        kind = "reference" if targets else "tracked"
        self._strips(f"{ROOT}/{'targets' if targets else 'tracked'}", grasps, [COLORS[kind]] * len(grasps),
                     [str(int(i)) for i in grasps.track_ids])

    def scalars(self, values: dict[str, float]) -> None:
        """Log per-frame numbers under ``/metrics``."""
        for name, value in values.items():
            self.rec.log(f"/metrics/{name}", self._rr.Scalars(float(value)))
