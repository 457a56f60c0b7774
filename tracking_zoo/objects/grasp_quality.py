"""Score arbitrary predicted grasps against the true object meshes, graspnetAPI-style.

Each grasp is judged on its own pose with the annotator's tests (:mod:`.contacts`): the fingers
close from the grasp's own opening width (clamped to [0, 10 cm]) onto the object meshes placed at
their poses; the score is the smallest friction coefficient that passes the antipodal test, or
-1 when the fingers find no contact pair on one object (an empty grasp), the opening is too small
for the object (a finger starts inside it), or the gripper body meets any object or the table.
No label is looked up.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..conventions import GRIPPER_HEIGHT, MAX_GRASP_WIDTH
from ..frames import ObjectInfo
from ..geometry import transform_points
from ..grasps import GraspGroup
from .contacts import (
    body_rays_collide,
    closing_contacts,
    contact_line_centres,
    friction_score,
    points_collide,
    raycasting_scene,
    table_collides,
)

_POINTS_CACHE: dict[str, np.ndarray] = {}


def object_collision_points(info: ObjectInfo, spacing: float | None = None) -> np.ndarray:
    """(N, 3) float32 surface points of an object in its own frame, about 6 mm apart (cached by mesh)."""
    from .annotation import COLLISION_SPACING, collision_points

    spacing = COLLISION_SPACING if spacing is None else spacing
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(info.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(info.faces, dtype=np.int64).tobytes())
    key = f"{h.hexdigest()}-{spacing}"
    if key not in _POINTS_CACHE:
        import trimesh

        mesh = trimesh.Trimesh(np.asarray(info.vertices), np.asarray(info.faces), process=False)
        _POINTS_CACHE[key] = collision_points(mesh, spacing)
    return _POINTS_CACHE[key]


@dataclass(frozen=True)
class GraspQuality:
    """Per-grasp results (M,): ``scores`` (mu or -1), ``object_ids`` (the object the contacts are on,
    -1 if none), ``mu`` (the exact smallest mu, inf if no contact pair), ``collision`` (body meets an
    object or the table), ``empty`` (no contact pair on one object)."""

    scores: np.ndarray
    object_ids: np.ndarray
    mu: np.ndarray
    collision: np.ndarray
    empty: np.ndarray


def grasp_quality(
    grasps: GraspGroup,
    objects: Mapping[int, ObjectInfo],
    poses: Mapping[int, np.ndarray],
    camera_pose: np.ndarray | None,
) -> GraspQuality:
    """Judge grasps (camera frame) against objects (id -> ObjectInfo) at poses (id -> (4, 4)
    camera-from-object); ``camera_pose`` (4, 4) world-from-camera puts the table at world z = 0
    (None: no table)."""
    m = len(grasps)
    ids = [int(i) for i in poses if int(i) in objects]
    if m == 0 or not ids:
        empty = np.ones(m, bool)
        return GraspQuality(np.full(m, -1.0), np.full(m, -1, np.int64), np.full(m, np.inf), np.zeros(m, bool), empty)
    import trimesh

    meshes, cloud = [], []
    for oid in ids:
        info, T = objects[oid], np.asarray(poses[oid], dtype=np.float64)
        meshes.append(trimesh.Trimesh(transform_points(T, info.vertices), np.asarray(info.faces), process=False))
        cloud.append(transform_points(T, object_collision_points(info)))
    scene = raycasting_scene(meshes)
    R = grasps.rotation_matrices
    t = grasps.translations
    w = np.clip(grasps.widths, 0.0, MAX_GRASP_WIDTH)
    d = grasps.depths
    con = closing_contacts(scene, contact_line_centres(t, R[:, :, 0], d), R[:, :, 1], w)
    collision = con.inside.copy()
    collision |= body_rays_collide(scene, t, R, w, d)
    collision |= points_collide(np.concatenate(cloud), t, R, w, d, GRIPPER_HEIGHT)
    if camera_pose is not None:
        collision |= table_collides(np.asarray(camera_pose, dtype=np.float64) @ grasps.poses, w, d)
    empty = ~con.valid
    scores = np.where(con.valid & ~collision, friction_score(con.mu), -1.0).astype(np.float64)
    obj_ids = np.where(con.valid, np.asarray(ids)[np.clip(con.geometry, 0, len(ids) - 1)], -1).astype(np.int64)
    return GraspQuality(scores, obj_ids, con.mu.astype(np.float64), collision, empty)


def evaluate_grasps(
    grasps: GraspGroup,
    objects: Mapping[int, ObjectInfo],
    poses: Mapping[int, np.ndarray],
    camera_pose: np.ndarray | None,
) -> np.ndarray:
    """(M,) float: each grasp's smallest passing mu, -1 if it fails, collides (objects or table) or is empty.

    See :func:`grasp_quality` for the arguments and the details.
    """
    return grasp_quality(grasps, objects, poses, camera_pose).scores
