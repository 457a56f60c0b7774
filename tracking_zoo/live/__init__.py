"""Grasps for a live camera or a user's recorded clouds: the detect + track loop without ground truth.

:class:`LiveTracker` (start with a frame and targets, step with a frame, get the grasps and the
step's latency) is what ``tz track`` runs; :func:`read_cloud` / :func:`make_cloud` /
:func:`to_frame` turn a user's cloud (file or arrays) into a :class:`tracking_zoo.Frame`;
:func:`save_frame` writes a frame as a cloud file. User guide: ``docs/live.md``.
"""

from .clouds import Cloud, make_cloud, read_cloud, save_frame, to_frame
from .session import LiveTracker, Step

__all__ = ["Cloud", "LiveTracker", "Step", "make_cloud", "read_cloud", "save_frame", "to_frame"]
