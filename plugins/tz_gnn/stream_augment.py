"""Windows cut from a training sequence, with the paper's training augmentation.

Per object, a translation in [-0.2, 0.2] m along camera x, y, z and a rotation in [-30, 30] deg
about the camera z axis through the object's origin (reached gradually over the window, so frame
0 is untouched and the last frame gets all of it); for the whole window, a rotation in [-30, 30]
deg about the camera x and z axes. Object poses, camera poses and points are moved together, so
the ground truth (and the correspondence labels built from it) stays exact.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from tracking_zoo.geometry import make_pose
from tracking_zoo.interfaces import TrainingSequence


@dataclass
class WindowSettings:
    """Windows of ``window`` frames (``stride`` apart) of sequences of ``frames``, and their augmentation.

    The field names and values are part of the feature cache's key (``stream_windows.feature_cache``).
    """

    objects: str = "train"
    window: int = 2
    frames: int = 8
    stride: int = 1  # frame step inside a window (>1 makes the motion between samples larger)
    max_objects: int = 8  # padding of the per-object arrays
    augment: bool = True
    max_object_shift: float = 0.2  # m
    max_object_rot_deg: float = 30.0
    max_scene_rot_deg: float = 30.0
    seed: int = 0


def _augment_transforms(rng: np.random.Generator, s: WindowSettings, L: int, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame per-object transforms (L, K, 4, 4) and one scene rotation (4, 4), camera frame."""
    K = len(centres)
    shift = rng.uniform(-s.max_object_shift, s.max_object_shift, size=(K, 3))
    rot = np.deg2rad(rng.uniform(-s.max_object_rot_deg, s.max_object_rot_deg, size=K))
    A = np.tile(np.eye(4), (L, K, 1, 1))
    for i in range(1, L):
        frac = i / (L - 1)
        for k in range(K):
            R = Rotation.from_rotvec([0.0, 0.0, frac * rot[k]]).as_matrix()
            A[i, k] = make_pose(R, centres[k] + frac * shift[k] - R @ centres[k])
    ax, az = np.deg2rad(rng.uniform(-s.max_scene_rot_deg, s.max_scene_rot_deg, size=2))
    S = make_pose(Rotation.from_euler("xz", [ax, az]).as_matrix(), np.zeros(3))
    return A, S


def make_window(seq: TrainingSequence, start: int, s: WindowSettings, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """``s.window`` frames of ``seq`` from ``start``, augmented when ``s.augment`` (``rng`` draws it).

    Returns: points (L, N, 3) float32 camera frame, colors (L, N, 3) float32 in [0, 1],
    point_object_ids (L, N) int64 (0 = table), object_ids (Kmax,) int64 (0 = padding),
    object_poses (L, Kmax, 4, 4) float64 camera-from-object, camera_poses (L, 4, 4) float64,
    frame_index (L,) int64.
    """
    L = s.window
    frames = start + s.stride * np.arange(L)
    pts = seq.points[frames].copy()
    cols = seq.colors[frames].astype(np.float32) / 255.0
    pids = seq.truth.point_object_ids[frames].astype(np.int64)
    poses = seq.truth.object_poses[frames].copy()
    cams = seq.camera_poses[frames].copy()
    ids = seq.truth.object_ids
    if s.augment:
        A, S = _augment_transforms(rng, s, L, poses[0, :, :3, 3])
        for i in range(L):
            for k, oid in enumerate(ids):
                sel = pids[i] == oid
                T = A[i, k]
                pts[i, sel] = pts[i, sel] @ T[:3, :3].T + T[:3, 3]
                poses[i, k] = T @ poses[i, k]
            pts[i] = pts[i] @ S[:3, :3].T
            poses[i] = S @ poses[i]
            cams[i] = cams[i] @ np.linalg.inv(S)
    Kmax = s.max_objects
    if len(ids) > Kmax:
        raise ValueError(f"a scene has {len(ids)} objects, more than max_objects={Kmax}")
    obj_ids = np.zeros(Kmax, np.int64)
    obj_ids[: len(ids)] = ids
    obj_poses = np.tile(np.eye(4), (L, Kmax, 1, 1))
    obj_poses[:, : len(ids)] = poses
    return {"points": pts.astype(np.float32), "colors": cols, "point_object_ids": pids, "object_ids": obj_ids,
            "object_poses": obj_poses, "camera_poses": cams, "frame_index": frames.astype(np.int64)}
