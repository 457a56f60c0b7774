"""Moving a target with its neighbours' correspondences (``tracker.output=transfer``; not in the paper).

With ``tracker.follow`` each target's reference side is placed at its last estimate
before matching, so what remains between the placed reference context and this
frame's detections is one frame's motion. The best matches of the context grasps
near the target (most on the same object; only mutual best matches with
``transfer_mutual``) each propose a displacement; the
one most agree with (within ``inlier_dist``) wins and its inliers are refitted as
a rigid motion (Kabsch, scipy). The target's estimate moves by it, so the output is
not limited to the detections; too few inliers and the target is lost. Pure numpy;
no ground truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tracking_zoo.conventions import GRIPPER_FLIP


@dataclass
class Motion:
    """A rigid motion T (4, 4) of one target's neighbourhood and its support (inlier count)."""

    T: np.ndarray
    inliers: int


def mutual_matches(S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows (C, M) of correspondence scores -> (row idx (P,), column idx (P,)) of mutual best matches."""
    if S.size == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    col = S.argmax(axis=1)
    back = S.argmax(axis=0)
    rows = np.nonzero(back[col] == np.arange(len(S)))[0]
    return rows, col[rows]


def estimate_motion(t_src: np.ndarray, t_dst: np.ndarray, inlier_dist: float, min_spread: float = 0.02,
                    R_src: np.ndarray | None = None, R_dst: np.ndarray | None = None) -> Motion | None:
    """Rigid motion from matched grasp centres t_src, t_dst (P, 3) (m).

    Each pair proposes a translation (its centre's displacement); the one that most
    pairs agree with (within ``inlier_dist``) wins. With the pairs' rotations R_src,
    R_dst (P, 3, 3) the rotation is the mean (scipy) of the inliers' relative rotations,
    each with the gripper flip nearer the identity (the residual motion is small), about
    the inliers' centroid. Without them the inliers are refitted as a full rigid motion
    (Kabsch, scipy) when at least three of them span ``min_spread`` m in two directions
    (else the rotation stays identity) and the refit keeps their support. Returns None
    without pairs.
    """
    if len(t_src) == 0:
        return None
    disp = t_dst - t_src  # (P, 3)
    close = np.linalg.norm(disp[:, None] - disp[None], axis=-1) <= inlier_dist  # (P, P)
    best = int(close.sum(axis=1).argmax())
    inl = np.nonzero(close[best])[0]
    T = np.eye(4)
    T[:3, 3] = disp[inl].mean(0)
    if R_src is not None:
        Q = np.einsum("pij,pkj->pik", R_dst[inl], R_src[inl])  # R_dst R_src^T
        Qf = np.einsum("pij,jk,plk->pil", R_dst[inl], GRIPPER_FLIP, R_src[inl])
        tr, trf = np.trace(Q, axis1=1, axis2=2), np.trace(Qf, axis1=1, axis2=2)
        Q = np.where((trf > tr)[:, None, None], Qf, Q)
        T[:3, :3] = Rotation.from_matrix(Q).mean().as_matrix()
        T[:3, 3] = t_dst[inl].mean(0) - T[:3, :3] @ t_src[inl].mean(0)
    elif len(inl) >= 3:
        a, b = t_dst[inl], t_src[inl]
        ca, cb = a.mean(0), b.mean(0)
        sv = np.linalg.svd(b - cb, compute_uv=False)
        if sv[1] / np.sqrt(len(inl)) >= min_spread:
            rot, _ = Rotation.align_vectors(a - ca, b - cb)
            K = np.eye(4)
            K[:3, :3] = rot.as_matrix()
            K[:3, 3] = ca - K[:3, :3] @ cb
            if (np.linalg.norm(b @ K[:3, :3].T + K[:3, 3] - a, axis=1) <= inlier_dist).sum() >= len(inl):
                T = K
    return Motion(T, int(len(inl)))


__all__ = ["Motion", "estimate_motion", "mutual_matches"]
