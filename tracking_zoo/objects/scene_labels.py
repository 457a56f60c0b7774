"""Scene-level grasp labels, computed on demand from the per-object labels and the poses.

Never stored per frame: a scene's labels are the objects' dense labels moved to the camera frame,
minus those that collide with another object or the table, and (given the observed cloud) minus
those whose grasp point was not seen.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import check_pose, transform_points
from ..grasps import DEPTH, HEIGHT, OBJECT_ID, ROT, SCORE, TRANS, WIDTH, GraspGroup
from .annotation import ObjectAnnotation
from .contacts import boxes_below_plane, points_collide
from .grasp_quality import object_collision_points
from .library import ObjectModel

#: A grasp point counts as visible within this distance of an observed point (m), as graspnet.
VISIBLE_DIST = 0.01


@dataclass(frozen=True, eq=False)
class SceneObject:
    """One object in a scene: id (> 0), model, its labels and its pose (4, 4) camera-from-object."""

    object_id: int
    model: ObjectModel
    annotation: ObjectAnnotation
    pose: np.ndarray


def scene_grasps(
    objects: list[SceneObject],
    camera_pose: np.ndarray,
    cloud: np.ndarray | None = None,
    max_mu: float | None = None,
) -> GraspGroup:
    """Collision-free force-closure labels of a scene in the camera frame (object ids set,
    score = 1.1 - mu).

    camera_pose (4, 4) world-from-camera (the table is world z = 0); cloud (N, 3) camera-frame
    observed points, or None to skip the visibility filter; max_mu keeps labels with mu <= max_mu.
    """
    camera_pose = check_pose(camera_pose, "camera_pose")
    tree = None
    if cloud is not None:
        from scipy.spatial import cKDTree

        cloud = np.asarray(cloud, dtype=np.float64).reshape(-1, 3)
        tree = cKDTree(cloud) if len(cloud) else None
    others_pts = [transform_points(o.pose, object_collision_points(o.model.info())) for o in objects]
    centres = [p.mean(0) for p in others_pts]
    radii = [np.linalg.norm(p - c, axis=1).max() for p, c in zip(others_pts, centres)]
    arrays = []
    for i, obj in enumerate(objects):
        # Filter plain arrays and build one GraspGroup at the end: each GraspGroup re-validates
        # its rotations, which dominates for the 10^5 labels of an object.
        T = check_pose(obj.pose, f"pose of object {obj.object_id}")
        arr = _label_array(obj.annotation, max_mu)
        if len(arr) == 0:
            continue
        R = np.einsum("ij,njk->nik", T[:3, :3], arr[:, ROT].reshape(-1, 3, 3))
        t = arr[:, TRANS] @ T[:3, :3].T + T[:3, 3]
        keep = np.ones(len(arr), bool)
        if cloud is not None:  # the cheap filters first
            if tree is None:
                keep[:] = False
            else:
                dist, _ = tree.query(t, distance_upper_bound=VISIBLE_DIST)
                keep &= np.isfinite(dist)
        Rw = np.einsum("ij,njk->nik", camera_pose[:3, :3], R[keep])
        tw = t[keep] @ camera_pose[:3, :3].T + camera_pose[:3, 3]
        keep[keep] = ~boxes_below_plane(Rw, tw, arr[keep, WIDTH], arr[keep, DEPTH], np.array([0.0, 0.0, 1.0, 0.0]))
        # other objects: only those within reach of this one's grasps
        rest = [
            p for j, p in enumerate(others_pts)
            if j != i and np.linalg.norm(centres[j] - centres[i]) < radii[i] + radii[j] + 0.2
        ]
        if rest and keep.any():
            k = np.nonzero(keep)[0]
            keep[k[points_collide(np.concatenate(rest), t[k], R[k], arr[k, WIDTH], arr[k, DEPTH], arr[k, HEIGHT])]] = False
        out = arr[keep]
        out[:, ROT] = R[keep].reshape(-1, 9)
        out[:, TRANS] = t[keep]
        out[:, OBJECT_ID] = obj.object_id
        arrays.append(out)
    if not arrays:
        return GraspGroup.empty()
    return GraspGroup(np.concatenate(arrays))


def _label_array(ann: ObjectAnnotation, max_mu: float | None) -> np.ndarray:
    """The (n, 17) graspnet rows of :meth:`ObjectAnnotation.grasps`, without building a GraspGroup."""
    from ..conventions import GRASP_ARRAY_LEN, GRIPPER_HEIGHT

    ok = (ann.scores > 0) & ~ann.collision
    if max_mu is not None:
        ok &= ann.scores <= max_mu + 1e-6
    p, v, a, d = np.nonzero(ok)
    arr = np.zeros((len(p), GRASP_ARRAY_LEN))
    arr[:, SCORE] = 1.1 - ann.scores[ok].astype(np.float64)
    arr[:, WIDTH] = ann.widths[ok]
    arr[:, HEIGHT] = GRIPPER_HEIGHT
    arr[:, DEPTH] = ann.depths[d]
    arr[:, ROT] = ann.rotations()[v, a].reshape(-1, 9)
    arr[:, TRANS] = ann.points[p]
    arr[:, OBJECT_ID] = -1
    return arr
