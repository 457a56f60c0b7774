"""Moving a target with its neighbours' correspondences (the hybrid pipeline, ``hybrid.py``; not in the paper).

In the hybrid pipeline each target's reference side is placed at its last estimate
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


def estimate_motion(t_src: np.ndarray, t_dst: np.ndarray, inlier_dist: float, min_spread: float = 0.02) -> Motion | None:
    """Rigid motion from matched grasp centres t_src, t_dst (P, 3) (m).

    Each pair proposes a translation (its centre's displacement); the one that most
    pairs agree with (within ``inlier_dist``) wins. The inliers are refitted as a full rigid motion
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
    if len(inl) >= 3:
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
