"""Training stream: pairs or L-frame windows cut from freshly generated sequences (torch).

Each DataLoader worker generates its own sequences (no references, so no grasp labels are
needed) from an independent seed, cuts them into windows and applies the paper's augmentation:
per object, a translation in [-0.2, 0.2] m along camera x, y, z and a rotation in [-30, 30] deg
about the camera z axis through the object's origin (reached gradually over the window, so frame
0 is untouched and the last frame gets all of it); for the whole window, a rotation in [-30, 30]
deg about the camera x and z axes. Object poses, camera poses and points are moved together, so
the ground truth (and the correspondence labels built from it) stays exact.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import torch
from scipy.spatial.transform import Rotation
from torch.utils.data import IterableDataset, get_worker_info

from tracking_zoo.geometry import make_pose

from . import Config, SplitConfig
from .storage import POINT_SCALE


@dataclasses.dataclass
class StreamSettings:
    """What the stream yields: windows of ``window`` frames (2 = pairs) cut from sequences of ``frames``."""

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


def _augment_transforms(rng: np.random.Generator, s: StreamSettings, L: int, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


def make_window(arrays: dict, start: int, s: StreamSettings, rng: np.random.Generator) -> dict[str, torch.Tensor]:
    """One sample from a generated sequence's arrays (storage.SEQUENCE_KEYS) starting at ``start``.

    Returns tensors: points (L, N, 3) float32 camera frame, colors (L, N, 3) float32 in [0, 1],
    point_object_ids (L, N) int64 (0 = table), object_ids (Kmax,) int64 (0 = padding),
    object_poses (L, Kmax, 4, 4) float64 camera-from-object, camera_poses (L, 4, 4) float64,
    frame_index (L,) int64.
    """
    L = s.window
    frames = start + s.stride * np.arange(L)
    pts = arrays["points"][frames].astype(np.float64) * POINT_SCALE
    cols = arrays["colors"][frames].astype(np.float32) / 255.0
    pids = arrays["point_object_ids"][frames].astype(np.int64)
    poses = arrays["object_poses"][frames].copy()
    cams = arrays["camera_poses"][frames].copy()
    ids = arrays["object_ids"]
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
    return {
        "points": torch.from_numpy(pts.astype(np.float32)),
        "colors": torch.from_numpy(cols),
        "point_object_ids": torch.from_numpy(pids),
        "object_ids": torch.from_numpy(obj_ids),
        "object_poses": torch.from_numpy(obj_poses),
        "camera_poses": torch.from_numpy(cams),
        "frame_index": torch.from_numpy(frames.astype(np.int64)),
    }


class TrainingStream(IterableDataset):
    """Endless samples (see :func:`make_window`) from sequences generated on the fly.

    cfg: the dataset Config (image size, points, motion ...); settings: StreamSettings. Worker w
    of n generates sequences w, w + n, w + 2n, ... of its seed, so workers never repeat each other
    and a run is reproducible for a fixed number of workers.
    """

    def __init__(self, cfg: Config | None = None, settings: StreamSettings | None = None) -> None:
        super().__init__()
        self.settings = settings or StreamSettings()
        s = self.settings
        if s.window < 2 or s.stride < 1 or (s.window - 1) * s.stride + 1 > s.frames:
            raise ValueError("StreamSettings: need window >= 2, stride >= 1 and (window - 1) * stride + 1 <= frames")
        self.cfg = copy.deepcopy(cfg) if cfg is not None else Config()
        self.cfg.seed = int(s.seed)
        self.cfg.splits = {"stream": SplitConfig(objects=s.objects, sequences=1, frames=s.frames)}

    def sequences(self, start: int = 0, step: int = 1):
        """Generated sequences (arrays dicts) with indices start, start + step, ..."""
        from .generate import generate_sequence
        from .objects_io import models_by_name

        models = list(models_by_name(self.settings.objects).values())
        index = start
        while True:
            arrays, _ = generate_sequence(self.cfg, "stream", index, models, with_references=False)
            yield index, arrays
            index += step

    def __iter__(self):
        info = get_worker_info()
        wid, nw = (info.id, info.num_workers) if info is not None else (0, 1)
        s = self.settings
        span = (s.window - 1) * s.stride + 1
        for index, arrays in self.sequences(wid, nw):
            rng = np.random.default_rng([s.seed, 104729, index])
            for start in range(0, s.frames - span + 1, max(1, span - 1)):
                yield make_window(arrays, start, s, rng)
