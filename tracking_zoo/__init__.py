"""tracking-zoo: target-referenced reactive grasping, as a framework of plugins.

Public API: the grasp and frame types, the plugin interfaces, ``hookimpl``.
Heavy dependencies (torch, open3d, sapien) are never imported here.
"""

from .kernels import passive_omp_wait, pin_openblas_kernel

pin_openblas_kernel()  # before anything imports numpy or torch: see tracking_zoo/kernels.py
passive_omp_wait()

from .errors import TrackingZooError  # noqa: E402
from .frames import Frame, FrameTruth, ObjectInfo, Sequence, SequenceTruth, Symmetry  # noqa: E402
from .grasps import GraspGroup  # noqa: E402
from .hookspecs import hookimpl  # noqa: E402
from .interfaces import Dataset, Detections, Detector, Executor, Tracker  # noqa: E402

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
