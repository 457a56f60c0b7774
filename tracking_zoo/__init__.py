"""tracking-zoo: target-referenced reactive grasping, as a framework of plugins.

Public API: the grasp and frame types, the plugin interfaces, ``hookimpl``.
Heavy dependencies (torch, open3d, sapien) are never imported here.
"""

from .errors import TrackingZooError
from .frames import Frame, FrameTruth, ObjectInfo, Sequence, SequenceTruth, Symmetry
from .grasps import GraspGroup
from .hookspecs import hookimpl
from .interfaces import Dataset, Detections, Detector, Executor, Tracker

__version__ = "0.1.0"
__all__ = [
    "Dataset",
    "Detections",
    "Detector",
    "Executor",
    "Frame",
    "FrameTruth",
    "GraspGroup",
    "ObjectInfo",
    "Sequence",
    "SequenceTruth",
    "Symmetry",
    "Tracker",
    "TrackingZooError",
    "hookimpl",
]
