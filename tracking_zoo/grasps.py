"""GraspGroup: an immutable stack of grasps in graspnet's 17-column layout.

Each row is ``[score, width, height, depth, R (9, row-major), t (3), object_id]``
(float64), the layout of graspnetAPI's ``GraspGroup``; the group adds one
``track_ids`` column (int64, -1 = no track) kept beside the array, never inside
it, so ``save_npy`` stays byte-compatible with ``GraspGroup.save_npy``.
Frames and axis conventions: :mod:`tracking_zoo.conventions`.

Rotations must be orthonormal to :data:`tracking_zoo.geometry.ORTHO_TOL`. Inside
:func:`repairing_rotations` (the core runs every detector's ``detect`` there,
:mod:`tracking_zoo.detector_output`) a group whose rotations are off by round-off, up to
:data:`REPAIR_TOL`, is projected onto the nearest rotations (:func:`nearest_rotations`) instead.
"""

from __future__ import annotations

import contextvars
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .conventions import GRASP_ARRAY_LEN
from .errors import DataError, InputError
from .geometry import ORTHO_TOL, check_pose, check_rotations, nms_indices

SCORE, WIDTH, HEIGHT, DEPTH = 0, 1, 2, 3
ROT = slice(4, 13)
TRANS = slice(13, 16)
OBJECT_ID = 16

#: Largest max |R^T R - I| that :func:`repairing_rotations` projects away (float32 network
#: outputs reach ~3e-4); a rotation further off is refused as it is outside it.
REPAIR_TOL = 1e-2
_REPAIRING = contextvars.ContextVar("tracking_zoo_repairing_rotations", default=False)


def orthonormality_error(R: np.ndarray) -> np.ndarray:
    """(N,) max |R^T R - I| of each rotation of R (N, 3, 3)."""
    R = np.asarray(R, dtype=np.float64)
    return np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max(axis=(1, 2))


def nearest_rotations(R: np.ndarray) -> np.ndarray:
    """The nearest rotations (N, 3, 3) (SVD, determinant +1) of near-rotations R (N, 3, 3)."""
    U, _, Vt = np.linalg.svd(np.asarray(R, dtype=np.float64))
    U[:, :, 2] *= np.sign(np.linalg.det(U @ Vt))[:, None]
    return U @ Vt


@contextmanager
def repairing_rotations() -> Iterator[None]:
    """Within it, GraspGroup projects rotations off by up to :data:`REPAIR_TOL` onto the nearest
    rotations (only those off by more than :data:`tracking_zoo.geometry.ORTHO_TOL`) instead of
    refusing them. The core runs every detector's ``detect`` inside it."""
    token = _REPAIRING.set(True)
    try:
        yield
    finally:
        _REPAIRING.reset(token)


def _repair(arr: np.ndarray) -> None:
    """Project, in place, the rotations of ``arr`` (N, 17) that are off by round-off (module docstring)."""
    R = arr[:, ROT].reshape(-1, 3, 3)
    err = orthonormality_error(R)
    off = (err > ORTHO_TOL) & (err <= REPAIR_TOL)
    if off.any():
        arr[off, ROT] = nearest_rotations(R[off]).reshape(-1, 9)


@dataclass(frozen=True, eq=False)
class GraspGroup:
    """N grasps: ``array`` (N, 17) float64 in graspnet layout, ``track_ids`` (N,) int64.

    Immutable: the arrays are read-only and every method returns a new group.
    Index with an int, a slice, an index array or a boolean mask; an int gives a
    group of one row (use ``group.array[i]`` for the raw row).
    """

    array: np.ndarray
    track_ids: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        arr = np.array(self.array, dtype=np.float64, copy=True)
        if arr.ndim == 1 and arr.size == 0:
            arr = arr.reshape(0, GRASP_ARRAY_LEN)
        if arr.ndim != 2 or arr.shape[1] != GRASP_ARRAY_LEN:
            raise InputError(
                f"grasp array must have shape (N, {GRASP_ARRAY_LEN}) in graspnet layout, got {arr.shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise InputError("grasp array contains NaN or inf")
        if len(arr) and _REPAIRING.get():
            _repair(arr)
        check_rotations(arr[:, ROT].reshape(-1, 3, 3), "grasp rotations")
        ids = self.track_ids
        ids = np.full(len(arr), -1, np.int64) if ids is None else np.array(ids, dtype=np.int64, copy=True)
        if ids.shape != (len(arr),):
            raise InputError(f"track_ids must have shape ({len(arr)},), got {ids.shape}")
        arr.setflags(write=False)
        ids.setflags(write=False)
        object.__setattr__(self, "array", arr)
        object.__setattr__(self, "track_ids", ids)

    # -- construction -------------------------------------------------------
    @classmethod
    def empty(cls) -> GraspGroup:
        """A group with no grasps."""
        return cls(np.zeros((0, GRASP_ARRAY_LEN)))

    @classmethod
    def from_parts(
        cls,
        rotations: np.ndarray,
        translations: np.ndarray,
        *,
        scores: np.ndarray | float = 1.0,
        widths: np.ndarray | float = 0.08,
        heights: np.ndarray | float = 0.02,
        depths: np.ndarray | float = 0.02,
        object_ids: np.ndarray | float = -1,
        track_ids: np.ndarray | None = None,
    ) -> GraspGroup:
        """Build from rotations (N,3,3) and translations (N,3); scalars broadcast."""
        R = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
        n = len(R)
        t = np.asarray(translations, dtype=np.float64).reshape(n, 3)
        arr = np.zeros((n, GRASP_ARRAY_LEN))
        arr[:, SCORE] = scores
        arr[:, WIDTH] = widths
        arr[:, HEIGHT] = heights
        arr[:, DEPTH] = depths
        arr[:, ROT] = R.reshape(n, 9)
        arr[:, TRANS] = t
        arr[:, OBJECT_ID] = object_ids
        return cls(arr, track_ids)

    @classmethod
    def concat(cls, groups: list[GraspGroup]) -> GraspGroup:
        """Stack groups (a list of GraspGroup) row-wise (track ids kept)."""
        if isinstance(groups, GraspGroup):  # a.concat(b) would stack b's rows alone
            raise TypeError("GraspGroup.concat takes a list of groups: GraspGroup.concat([a, b])")
        if not groups:
            return cls.empty()
        return cls(np.concatenate([g.array for g in groups]), np.concatenate([g.track_ids for g in groups]))

    # -- accessors (graspnetAPI names) ---------------------------------------
    def __len__(self) -> int:
        return len(self.array)

    def __getitem__(self, index: int | slice | np.ndarray | list) -> GraspGroup:
        if isinstance(index, (int, np.integer)):
            i = int(index)
            if not -len(self) <= i < len(self):
                raise IndexError(f"grasp index {i} out of range for {len(self)} grasps")
            index = slice(i, i + 1 if i != -1 else None)
        return GraspGroup(self.array[index], self.track_ids[index])

    @property
    def scores(self) -> np.ndarray:
        """(N,) scores."""
        return self.array[:, SCORE]

    @property
    def widths(self) -> np.ndarray:
        """(N,) opening widths in m."""
        return self.array[:, WIDTH]

    @property
    def heights(self) -> np.ndarray:
        """(N,) gripper heights in m."""
        return self.array[:, HEIGHT]

    @property
    def depths(self) -> np.ndarray:
        """(N,) depths in m."""
        return self.array[:, DEPTH]

    @property
    def rotation_matrices(self) -> np.ndarray:
        """(N, 3, 3) rotations (columns: approach, closing, height)."""
        return self.array[:, ROT].reshape(-1, 3, 3)

    @property
    def translations(self) -> np.ndarray:
        """(N, 3) grasp centres in m."""
        return self.array[:, TRANS]

    @property
    def object_ids(self) -> np.ndarray:
        """(N,) object ids as int64 (-1 when unknown)."""
        return self.array[:, OBJECT_ID].astype(np.int64)

    @property
    def poses(self) -> np.ndarray:
        """(N, 4, 4) grasp poses."""
        T = np.zeros((len(self), 4, 4))
        T[:, :3, :3] = self.rotation_matrices
        T[:, :3, 3] = self.translations
        T[:, 3, 3] = 1.0
        return T

    # -- derived groups -------------------------------------------------------
    def with_columns(self, **columns: np.ndarray | float) -> GraspGroup:
        """Copy with some columns replaced: scores, widths, heights, depths, object_ids, track_ids (scalars broadcast)."""
        arr = self.array.copy()
        ids = np.broadcast_to(np.asarray(columns.pop("track_ids", self.track_ids), dtype=np.int64), (len(arr),))
        names = {"scores": SCORE, "widths": WIDTH, "heights": HEIGHT, "depths": DEPTH, "object_ids": OBJECT_ID}
        for key, value in columns.items():
            if key not in names:
                raise InputError(f"unknown grasp column '{key}'; known: {', '.join(names)}, track_ids")
            arr[:, names[key]] = value
        return GraspGroup(arr, ids)

    def with_poses(self, poses: np.ndarray) -> GraspGroup:
        """Copy with rotations and translations taken from poses (N, 4, 4)."""
        poses = check_pose(poses, "grasp poses")
        arr = self.array.copy()
        arr[:, ROT] = poses[:, :3, :3].reshape(-1, 9)
        arr[:, TRANS] = poses[:, :3, 3]
        return GraspGroup(arr, self.track_ids)

    def transform(self, T: np.ndarray) -> GraspGroup:
        """Return the group moved by one rigid transform T (4, 4): G -> T G."""
        T = check_pose(T, "transform")
        arr = self.array.copy()
        R = np.einsum("ij,njk->nik", T[:3, :3], self.rotation_matrices)
        arr[:, ROT] = R.reshape(-1, 9)
        arr[:, TRANS] = self.translations @ T[:3, :3].T + T[:3, 3]
        return GraspGroup(arr, self.track_ids)

    def sort_by_score(self) -> GraspGroup:
        """Return the group sorted by descending score (stable)."""
        return self[np.argsort(-self.scores, kind="stable")]

    def nms(self, dist: float | None = None, angle: float | None = None) -> GraspGroup:
        """Greedy NMS on the grasp distance (defaults 3 cm, 30 deg); sorted by score."""
        kwargs = {k: v for k, v in (("dist", dist), ("angle", angle)) if v is not None}
        return self[nms_indices(self.scores, self.translations, self.rotation_matrices, **kwargs)]

    # -- files -------------------------------------------------------------
    def save_npy(self, path: str | Path) -> None:
        """Write the (N, 17) float64 array with ``np.save`` (as graspnetAPI does)."""
        np.save(path, self.array)

    @classmethod
    def from_npy(cls, path: str | Path) -> GraspGroup:
        """Read a graspnetAPI ``.npy`` grasp file; track ids are set to -1."""
        try:
            arr = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as exc:
            raise DataError(f"cannot read grasp file {path}: {exc}") from None
        try:
            return cls(arr)
        except InputError as exc:
            raise DataError(f"{path}: {exc}") from None

    def __repr__(self) -> str:
        return f"GraspGroup({len(self)} grasps)"
