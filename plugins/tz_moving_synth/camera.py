"""Pinhole intrinsics and look-at camera poses (OpenCV camera frame, world z up)."""

from __future__ import annotations

import numpy as np

from tracking_zoo.geometry import make_pose


def intrinsics(width: int, height: int, fov_deg: float) -> np.ndarray:
    """(3, 3) pinhole matrix for a horizontal field of view ``fov_deg`` and square pixels."""
    f = (width / 2.0) / np.tan(np.deg2rad(fov_deg) / 2.0)
    return np.array([[f, 0.0, width / 2.0], [0.0, f, height / 2.0], [0.0, 0.0, 1.0]])


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = np.array([0.0, 0.0, 1.0])) -> np.ndarray:
    """World-from-camera pose (4, 4) of a camera at ``eye`` (3,) looking at ``target`` (3,).

    OpenCV axes: z towards the target, y downwards in the image, x to the right.
    ``up`` must not be parallel to the viewing direction.
    """
    z = np.asarray(target, float) - np.asarray(eye, float)
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return make_pose(np.stack([x, y, z], axis=1), np.asarray(eye, float))


def camera_rays(K: np.ndarray, width: int, height: int) -> np.ndarray:
    """(H, W, 3) ray directions in the camera frame with z = 1, through pixel centres.

    With z = 1 the ray parameter of a hit is its depth.
    """
    u = np.arange(width) + 0.5
    v = np.arange(height) + 0.5
    uu, vv = np.meshgrid(u, v)
    return np.stack([(uu - K[0, 2]) / K[0, 0], (vv - K[1, 2]) / K[1, 1], np.ones_like(uu)], axis=-1)
