"""Observations (what trackers see) and ground truth (what only metrics and training see).

:class:`Frame` carries no ground truth at all. :class:`FrameTruth` and
:class:`SequenceTruth` are separate types, handed by the harness to metrics and
training code only, and to a detector that declares ``reads_truth`` (the ``oracle``'s public
detections, through ``tracking_zoo.eval.runner.detector_call``); no tracker method receives them.
Frames and units: :mod:`tracking_zoo.conventions`.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from .errors import InputError
from .geometry import check_pose, make_pose
from .grasps import GraspGroup


#: The colour of every point of a frame built with ``colors=None``.
NO_COLOUR = 0.5


def _readonly(a: np.ndarray, dtype: type) -> np.ndarray:
    a = np.array(a, dtype=dtype, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Frame:
    """One observation.

    points (N, 3) float32 in m, camera frame; colors (N, 3) float32 in [0, 1]
    (None: a cloud without colours, stored as :data:`NO_COLOUR` grey); timestamp in s; intrinsics (3, 3); camera_pose (4, 4) world-from-camera;
    image_size (width, height) in pixels; index: 0-based frame number.
    """

    points: np.ndarray
    colors: np.ndarray | None
    timestamp: float
    intrinsics: np.ndarray
    camera_pose: np.ndarray
    image_size: tuple[int, int] = (640, 360)
    index: int = 0

    def __post_init__(self) -> None:
        pts = np.asarray(self.points)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise InputError(f"frame {self.index}: points must have shape (N, 3), got {pts.shape}")
        if len(pts) == 0:
            raise InputError(f"frame {self.index}: the point cloud is empty")
        if not np.all(np.isfinite(pts)):
            raise InputError(f"frame {self.index}: the point cloud contains NaN or inf")
        # A depth-only sensor has no colours: a neutral grey keeps colour-using plugins defined.
        cols = np.full(pts.shape, NO_COLOUR, np.float32) if self.colors is None else np.asarray(self.colors)
        if cols.shape != pts.shape:
            raise InputError(f"frame {self.index}: colors must have shape {pts.shape}, got {cols.shape}")
        if not np.all(np.isfinite(cols)):
            raise InputError(f"frame {self.index}: colors contain NaN or inf")
        K = np.asarray(self.intrinsics, dtype=np.float64)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)):
            raise InputError(f"frame {self.index}: intrinsics must be a finite (3, 3) matrix")
        object.__setattr__(self, "points", _readonly(pts, np.float32))
        object.__setattr__(self, "colors", _readonly(np.clip(cols, 0.0, 1.0), np.float32))
        object.__setattr__(self, "intrinsics", _readonly(K, np.float64))
        object.__setattr__(self, "camera_pose", _readonly(check_pose(self.camera_pose, f"frame {self.index} camera_pose"), np.float64))


@dataclass(frozen=True, eq=False)
class Symmetry:
    """Shape symmetry of an object, in its own frame.

    kind: "none", "discrete" (``transforms`` (S, 4, 4), identity included) or
    "revolution" (about ``axis`` (3,) through ``origin`` (3,)).
    """

    kind: Literal["none", "discrete", "revolution"] = "none"
    transforms: np.ndarray | None = None
    axis: np.ndarray | None = None
    origin: np.ndarray | None = None

    def group(self, revolution_steps: int = 72) -> np.ndarray:
        """The symmetry transforms (S, 4, 4); a revolution is sampled every 360/steps deg."""
        if self.kind == "none":
            return np.eye(4)[None]
        if self.kind == "discrete":
            return np.asarray(self.transforms, dtype=np.float64)
        from scipy.spatial.transform import Rotation

        axis = np.asarray(self.axis, dtype=np.float64)
        axis = axis / np.linalg.norm(axis)
        origin = np.zeros(3) if self.origin is None else np.asarray(self.origin, dtype=np.float64)
        angles = np.linspace(0.0, 2 * np.pi, revolution_steps, endpoint=False)
        R = Rotation.from_rotvec(angles[:, None] * axis).as_matrix()
        t = origin - np.einsum("nij,j->ni", R, origin)
        return make_pose(R, t)

    def to_dict(self) -> dict:
        """JSON-ready form."""
        out: dict = {"kind": self.kind}
        if self.transforms is not None:
            out["transforms"] = np.asarray(self.transforms).tolist()
        if self.axis is not None:
            out["axis"] = np.asarray(self.axis).tolist()
        if self.origin is not None:
            out["origin"] = np.asarray(self.origin).tolist()
        return out

    @classmethod
    def from_dict(cls, d: Mapping) -> Symmetry:
        """Inverse of :meth:`to_dict`."""
        arr = lambda k: None if d.get(k) is None else np.asarray(d[k], dtype=np.float64)  # noqa: E731
        return cls(d.get("kind", "none"), arr("transforms"), arr("axis"), arr("origin"))


@dataclass(frozen=True, eq=False)
class ObjectInfo:
    """An object of a scene: name, mesh (vertices (V, 3) m, faces (F, 3)) in its own frame, symmetry."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    symmetry: Symmetry = field(default_factory=Symmetry)


@dataclass(frozen=True, eq=False)
class FrameTruth:
    """Ground truth of one frame.

    object_ids (K,) int64 (> 0); object_poses (K, 4, 4) camera-from-object;
    point_object_ids (N,) int64, one per ``Frame.points`` row (0 = table or
    background); targets: the K_t reference grasps moved to this frame
    (G_k^j = T_o^j (T_o^1)^-1 G_k^1, track ids 0..K_t-1, object ids set);
    presence (K_t,) bool as docs/definitions.md defines it; contacts (K_t, 2, 3) m.
    """

    object_ids: np.ndarray
    object_poses: np.ndarray
    point_object_ids: np.ndarray
    targets: GraspGroup
    presence: np.ndarray
    contacts: np.ndarray | None = None

    def pose_of(self, object_id: int) -> np.ndarray:
        """Camera-from-object pose (4, 4) of one object."""
        idx = np.nonzero(self.object_ids == object_id)[0]
        if idx.size == 0:
            raise KeyError(f"object {object_id} not in this frame")
        return self.object_poses[idx[0]]


@dataclass(frozen=True, eq=False)
class SequenceTruth:
    """Ground truth of a sequence: per-frame truth and the objects (with symmetries)."""

    frames: list[FrameTruth]
    objects: Mapping[int, ObjectInfo]

    def target_poses(self, j: int, k: int, revolution_steps: int = 72) -> np.ndarray:
        """Every ground-truth pose (S, 4, 4) of target k at frame j, over its object's symmetry.

        G = T_o^j S (T_o^1)^-1 G_k^1 for each symmetry transform S (object frame).
        """
        first, now = self.frames[0], self.frames[j]
        g1 = first.targets.poses[k]
        oid = int(first.targets.object_ids[k])
        T1, Tj = first.pose_of(oid), now.pose_of(oid)
        sym = self.objects[oid].symmetry.group(revolution_steps) if oid in self.objects else np.eye(4)[None]
        from .geometry import invert_pose

        return Tj @ sym @ invert_pose(T1) @ g1


class Sequence(Protocol):
    """A sequence of a dataset split.

    ``references`` (the target grasps in frame 0, track ids 0..K-1) is what the
    tracker is given; ``truth()`` is for metrics and training only.
    """

    name: str
    split: str

    @property
    def num_frames(self) -> int: ...

    @property
    def references(self) -> GraspGroup: ...

    def frames(self) -> Iterator[Frame]: ...

    def truth(self) -> SequenceTruth: ...
