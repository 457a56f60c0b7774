"""Scene-level grasp labels, computed on demand from the per-object labels and the poses.

Never stored per frame: a scene's labels are the objects' dense labels moved to the camera frame,
minus those that collide with another object or the table, and (given the observed cloud) minus
those whose grasp point was not seen.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import check_pose, transform_points
from ..grasps import GraspGroup
from .annotation import ObjectAnnotation
from .contacts import points_collide, table_collides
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
    groups = []
    for i, obj in enumerate(objects):
        g = obj.annotation.grasps(max_mu).transform(check_pose(obj.pose, f"pose of object {obj.object_id}"))
        if len(g) == 0:
            continue
        keep = ~table_collides(camera_pose @ g.poses, g.widths, g.depths)
        if cloud is not None:
            if tree is None:
                keep[:] = False
            else:
                dist, _ = tree.query(g.translations, distance_upper_bound=VISIBLE_DIST)
                keep &= np.isfinite(dist)
        g = g[keep]
        rest = [p for j, p in enumerate(others_pts) if j != i]
        if rest and len(g):
            hit = points_collide(np.concatenate(rest), g.translations, g.rotation_matrices, g.widths, g.depths, g.heights)
            g = g[~hit]
        groups.append(g.with_columns(object_ids=float(obj.object_id)))
    return GraspGroup.concat(groups)
