"""Wrist-camera observations -> :class:`tracking_zoo.Frame` in the ready-pose camera frame.

As in the paper, the cloud of every tick is expressed in the frame of the camera at its ready
pose (a fixed virtual camera), through the known extrinsics of the moving wrist camera, so that
the arm's own motion does not look like object motion. The robot's own points (known
self-geometry) and everything outside the workspace box are removed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracking_zoo.frames import Frame
from tracking_zoo.geometry import invert_pose, transform_points

#: OpenGL camera (x right, y up, z backward) -> OpenCV camera (x right, y down, z forward).
GL_TO_CV = np.diag([1.0, -1.0, -1.0, 1.0])


@dataclass(frozen=True, eq=False)
class Observation:
    """One tick: the tracker's ``frame`` plus what only the judge and the recording use.

    point_seg (N,) int64: segmentation id per ``frame.points`` row (ground truth: never shown to
    a tracker); world_points (N, 3); image (H, W, 3) uint8; camera_pose (4, 4) world-from-camera
    (OpenCV) of the wrist camera now.
    """

    frame: Frame
    point_seg: np.ndarray
    world_points: np.ndarray
    image: np.ndarray
    camera_pose: np.ndarray


def camera_pose_cv(obs: dict, camera: str = "hand_camera") -> np.ndarray:
    """World-from-camera (OpenCV) pose (4, 4) of ``camera`` in a ManiSkill observation."""
    return obs["sensor_param"][camera]["cam2world_gl"][0].cpu().numpy().astype(np.float64) @ GL_TO_CV


def camera_view(obs: dict, camera: str = "hand_camera") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(image (H, W, 3) uint8, intrinsics (3, 3), world-from-camera (OpenCV) (4, 4)) of ``camera``."""
    rgb = obs["pointcloud"]["rgb"][0].cpu().numpy()
    K = obs["sensor_param"][camera]["intrinsic_cv"][0].cpu().numpy().astype(np.float64)
    h = int(round(K[1, 2] * 2))
    w = len(rgb) // max(h, 1)
    image = rgb.reshape(h, w, 3).astype(np.uint8) if h * w == len(rgb) else np.zeros((1, 1, 3), np.uint8)
    return image, K, camera_pose_cv(obs, camera)


def make_observation(
    obs: dict,
    ready_pose: np.ndarray,
    exclude_ids: list[int],
    workspace: tuple[np.ndarray, np.ndarray],
    max_points: int,
    rng: np.random.Generator,
    index: int,
    timestamp: float,
    camera: str = "hand_camera",
) -> Observation | None:
    """Build the tick's observation; None when no point is left (nothing in view).

    ready_pose: (4, 4) world-from-camera (OpenCV) at the ready pose; workspace: (lo (3,), hi (3,))
    world box; at most ``max_points`` points are kept (uniform subsample from ``rng``).
    """
    pc = obs["pointcloud"]
    xyzw = pc["xyzw"][0].cpu().numpy()
    rgb = pc["rgb"][0].cpu().numpy()
    seg = pc["segmentation"][0, :, 0].cpu().numpy().astype(np.int64)
    image, K, cam_pose = camera_view(obs, camera)
    h, w = image.shape[:2]
    lo, hi = workspace
    keep = (xyzw[:, 3] > 0) & ~np.isin(seg, exclude_ids)
    keep &= np.all((xyzw[:, :3] >= lo) & (xyzw[:, :3] <= hi), axis=1)
    idx = np.nonzero(keep)[0]
    if idx.size == 0:
        return None
    if idx.size > max_points:
        idx = np.sort(rng.choice(idx, size=max_points, replace=False))
    world = xyzw[idx, :3].astype(np.float64)
    points = transform_points(invert_pose(ready_pose), world)
    frame = Frame(
        points=points.astype(np.float32),
        colors=(rgb[idx] / 255.0).astype(np.float32),
        timestamp=float(timestamp),
        intrinsics=K,
        camera_pose=ready_pose,
        image_size=(w, h),
        index=index,
    )
    return Observation(frame, seg[idx], world, image, cam_pose)
