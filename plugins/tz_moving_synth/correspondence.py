"""Training correspondence labels between the grasps of two frames (the official code's rule).

Two grasps correspond when they lie on the same object (id > 0) and, expressed in that object's
frame, differ by at most CORR_LABEL_DIST in translation and CORR_LABEL_ANGLE in rotation (the
project's flip-symmetric rotation distance).
"""

from __future__ import annotations

import numpy as np

from tracking_zoo.conventions import CORR_LABEL_ANGLE, CORR_LABEL_DIST
from tracking_zoo.geometry import invert_pose, pairwise_grasp_distance
from tracking_zoo.grasps import GraspGroup


def grasp_object_ids(grasps: GraspGroup, points: np.ndarray, point_object_ids: np.ndarray) -> np.ndarray:
    """(M,) int64 object id under each grasp: the id of the observed point nearest its centre.

    For detected grasps, which carry no object id (the official code reads the seed point's
    segment id in the same way). points (N, 3), point_object_ids (N,).
    """
    from scipy.spatial import cKDTree

    if len(grasps) == 0:
        return np.zeros(0, np.int64)
    _, idx = cKDTree(np.asarray(points, np.float64)).query(grasps.translations)
    return np.asarray(point_object_ids, np.int64)[idx]


def to_object_frames(grasps: GraspGroup, object_ids: np.ndarray, poses: dict[int, np.ndarray]) -> np.ndarray:
    """(M, 4, 4) grasp poses in their objects' frames (identity-free rows stay in the camera frame for id <= 0)."""
    G = grasps.poses
    out = G.copy()
    for oid in np.unique(object_ids):
        if oid <= 0 or int(oid) not in poses:
            continue
        sel = object_ids == oid
        out[sel] = invert_pose(poses[int(oid)]) @ G[sel]
    return out


def correspondence_labels(
    grasps_a: GraspGroup,
    ids_a: np.ndarray,
    poses_a: dict[int, np.ndarray],
    grasps_b: GraspGroup,
    ids_b: np.ndarray,
    poses_b: dict[int, np.ndarray],
    dist: float = CORR_LABEL_DIST,
    angle: float = CORR_LABEL_ANGLE,
) -> np.ndarray:
    """(Ma, Mb) bool: which grasps of frame a correspond to which of frame b.

    grasps_*: camera frame of their frame; ids_*: (M,) object id of each grasp (see
    :func:`grasp_object_ids`); poses_*: camera-from-object pose per object id in that frame.
    """
    ids_a = np.asarray(ids_a, np.int64)
    ids_b = np.asarray(ids_b, np.int64)
    A = to_object_frames(grasps_a, ids_a, poses_a)
    B = to_object_frames(grasps_b, ids_b, poses_b)
    dt, dR = pairwise_grasp_distance(A[:, :3, 3], A[:, :3, :3], B[:, :3, 3], B[:, :3, :3])
    same = (ids_a[:, None] == ids_b[None, :]) & (ids_a[:, None] > 0)
    known_a = np.array([int(o) in poses_a for o in ids_a], bool)
    known_b = np.array([int(o) in poses_b for o in ids_b], bool)
    return same & known_a[:, None] & known_b[None, :] & (dt <= dist) & (dR <= angle)


def frame_labels(truth_a, truth_b, grasps_a: GraspGroup, points_a, grasps_b: GraspGroup, points_b) -> np.ndarray:
    """Labels for detected grasps of two frames of one sequence, from their FrameTruth and clouds."""
    ids_a = grasp_object_ids(grasps_a, points_a, truth_a.point_object_ids)
    ids_b = grasp_object_ids(grasps_b, points_b, truth_b.point_object_ids)
    pa = {int(o): p for o, p in zip(truth_a.object_ids, truth_a.object_poses)}
    pb = {int(o): p for o, p in zip(truth_b.object_ids, truth_b.object_poses)}
    return correspondence_labels(grasps_a, ids_a, pa, grasps_b, ids_b, pb)
