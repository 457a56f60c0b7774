"""Rigid transforms, the project's grasp distance, and grasp NMS.

The grasp distance of docs/definitions.md: translation dt = ||t1 - t2|| and rotation
dR = min(angle(R1^T R2), angle(R1^T R2 F)) with F = diag(1, -1, -1) (the gripper
flip). Metrics, NMS, the ``nearest`` tracker and the labels all use it.
"""

from __future__ import annotations

import numpy as np

from .conventions import GRIPPER_FLIP, SAME_GRASP_ANGLE, SAME_GRASP_DIST
from .errors import InputError

ORTHO_TOL = 1e-4


def check_rotations(R: np.ndarray, what: str = "rotation") -> np.ndarray:
    """Validate rotations of shape (..., 3, 3): finite, orthonormal, det +1.

    Returns R as float64; raises :class:`InputError` naming ``what`` otherwise.
    """
    R = np.asarray(R, dtype=np.float64)
    if R.shape[-2:] != (3, 3):
        raise InputError(f"{what}: expected shape (..., 3, 3), got {R.shape}")
    if not np.all(np.isfinite(R)):
        raise InputError(f"{what}: contains NaN or inf")
    if R.size:
        err = np.abs(np.einsum("...ji,...jk->...ik", R, R) - np.eye(3)).max()
        if err > ORTHO_TOL:
            raise InputError(f"{what}: not orthonormal (max |R^T R - I| = {err:.2e})")
        if np.any(np.linalg.det(R) < 0):
            raise InputError(f"{what}: determinant -1 (a reflection, not a rotation)")
    return R


def check_pose(T: np.ndarray, what: str = "pose") -> np.ndarray:
    """Validate a rigid transform of shape (..., 4, 4); return it as float64."""
    T = np.asarray(T, dtype=np.float64)
    if T.shape[-2:] != (4, 4):
        raise InputError(f"{what}: expected shape (..., 4, 4), got {T.shape}")
    if not np.all(np.isfinite(T)):
        raise InputError(f"{what}: contains NaN or inf")
    check_rotations(T[..., :3, :3], what)
    if T.size and np.abs(T[..., 3, :] - np.array([0, 0, 0, 1.0])).max() > 1e-6:
        raise InputError(f"{what}: last row is not [0, 0, 0, 1]")
    return T


def make_pose(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Stack rotations (..., 3, 3) and translations (..., 3) into poses (..., 4, 4)."""
    R = np.asarray(R, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)
    T = np.zeros(R.shape[:-2] + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = t
    T[..., 3, 3] = 1.0
    return T


def invert_pose(T: np.ndarray) -> np.ndarray:
    """Invert rigid transforms (..., 4, 4) without a general matrix inverse."""
    T = np.asarray(T, dtype=np.float64)
    R = np.swapaxes(T[..., :3, :3], -1, -2)
    return make_pose(R, -np.einsum("...ij,...j->...i", R, T[..., :3, 3]))


def transform_points(T: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Apply one transform (4, 4) to points (N, 3); returns (N, 3)."""
    T = np.asarray(T, dtype=np.float64)
    return np.asarray(p, dtype=np.float64) @ T[:3, :3].T + T[:3, 3]


def project_points(K: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Pixel coordinates (N, 2) (continuous, pixel centres at +0.5) of camera-frame points (N, 3)
    through the pinhole matrix K (3, 3); NaN for points not in front of the camera."""
    p = np.asarray(p, float)
    z = np.where(p[:, 2] > 1e-9, p[:, 2], np.nan)
    return np.stack([K[0, 0] * p[:, 0] / z + K[0, 2], K[1, 1] * p[:, 1] / z + K[1, 2]], axis=1)


def rotation_angle(R: np.ndarray) -> np.ndarray:
    """Rotation angle in radians of rotations (..., 3, 3), in [0, pi]."""
    tr = np.trace(R, axis1=-2, axis2=-1)
    return np.arccos(np.clip((tr - 1.0) / 2.0, -1.0, 1.0))


def grasp_rotation_distance(R1: np.ndarray, R2: np.ndarray) -> np.ndarray:
    """Flip-symmetric rotation distance (rad) between broadcastable (..., 3, 3) stacks.

    min(angle(R1^T R2), angle(R1^T R2 F)), F = diag(1, -1, -1).
    """
    M = np.einsum("...ji,...jk->...ik", R1, R2)  # R1^T R2
    # trace(M F) = M00 - M11 - M22: no need to form M F.
    tr = np.trace(M, axis1=-2, axis2=-1)
    tr_flip = M[..., 0, 0] - M[..., 1, 1] - M[..., 2, 2]
    best = np.maximum(tr, tr_flip)
    return np.arccos(np.clip((best - 1.0) / 2.0, -1.0, 1.0))


def grasp_distance(
    t1: np.ndarray, R1: np.ndarray, t2: np.ndarray, R2: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The grasp distance (docs/definitions.md) between broadcastable grasp stacks.

    Takes translations (..., 3) and rotations (..., 3, 3); returns (dt (...) in m,
    dR (...) in rad).
    """
    dt = np.linalg.norm(np.asarray(t1) - np.asarray(t2), axis=-1)
    return dt, grasp_rotation_distance(R1, R2)


def pairwise_grasp_distance(
    t1: np.ndarray, R1: np.ndarray, t2: np.ndarray, R2: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """All-pairs grasp distance: (N,3),(N,3,3) x (M,3),(M,3,3) -> dt (N,M), dR (N,M)."""
    dt = np.linalg.norm(t1[:, None, :] - t2[None, :, :], axis=-1)
    M = np.einsum("nji,mjk->nmik", R1, R2)
    tr = np.trace(M, axis1=-2, axis2=-1)
    tr_flip = M[..., 0, 0] - M[..., 1, 1] - M[..., 2, 2]
    dR = np.arccos(np.clip((np.maximum(tr, tr_flip) - 1.0) / 2.0, -1.0, 1.0))
    return dt, dR


def pairwise_grasp_cost(t1: np.ndarray, R1: np.ndarray, t2: np.ndarray, R2: np.ndarray) -> np.ndarray:
    """All-pairs matching cost dt / 3 cm + dR / 30 deg (docs/definitions.md): (N,3),(N,3,3) x (M,3),(M,3,3) -> (N, M)."""
    dt, dR = pairwise_grasp_distance(t1, R1, t2, R2)
    return dt / SAME_GRASP_DIST + dR / SAME_GRASP_ANGLE


def nms_indices(
    scores: np.ndarray,
    t: np.ndarray,
    R: np.ndarray,
    dist: float = SAME_GRASP_DIST,
    angle: float = SAME_GRASP_ANGLE,
) -> np.ndarray:
    """Greedy grasp NMS on the grasp distance; returns kept indices, best score first.

    A grasp is suppressed when a kept, higher-scoring grasp lies within ``dist``
    (m) AND ``angle`` (rad). Vectorised per kept grasp: O(N * kept).
    """
    order = np.argsort(-np.asarray(scores), kind="stable")
    t = np.asarray(t, dtype=np.float64)[order]
    R = np.asarray(R, dtype=np.float64)[order]
    alive = np.ones(len(order), dtype=bool)
    keep: list[int] = []
    cos_thresh = 2.0 * np.cos(angle) + 1.0  # angle < thresh  <=>  trace > this
    for i in range(len(order)):
        if not alive[i]:
            continue
        keep.append(i)
        rest = np.nonzero(alive[i + 1 :])[0] + i + 1
        if rest.size == 0:
            break
        close_t = np.linalg.norm(t[rest] - t[i], axis=1) < dist
        cand = rest[close_t]
        if cand.size:
            M = np.einsum("ji,njk->nik", R[i], R[cand])
            tr = np.maximum(np.trace(M, axis1=1, axis2=2), M[:, 0, 0] - M[:, 1, 1] - M[:, 2, 2])
            alive[cand[tr > cos_thresh]] = False
    return order[np.asarray(keep, dtype=np.int64)]


def flip_grasp_rotation(R: np.ndarray) -> np.ndarray:
    """Return the equivalent rotation turned by pi about the approach axis (R @ F)."""
    return np.asarray(R) @ GRIPPER_FLIP
