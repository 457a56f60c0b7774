"""An object's annotated grasps in its own frame, with the contact points of each, cached per process.

The labels are :func:`tracking_zoo.objects.annotation.annotate`'s (read from the annotation cache
when the dataset computed them with the same settings, else computed and cached); the contacts
are where the closing fingers touch the mesh (:func:`tracking_zoo.objects.references.contacts_in_object_frame`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracking_zoo.frames import ObjectInfo


@dataclass(frozen=True, eq=False)
class ObjectLabels:
    """grasps (n, 17) graspnet rows in the object frame (object id -1); contacts (n, 2, 3) m, object frame;
    surface (s, 3) surface points about 6 mm apart (the gripper collision check of other objects' grasps)."""

    grasps: np.ndarray
    contacts: np.ndarray
    surface: np.ndarray


_CACHE: dict[tuple, ObjectLabels] = {}


def object_labels(info: ObjectInfo, annotation_points: int, annotation_views: int, max_mu: float) -> ObjectLabels:
    """The labels of one object (mu <= max_mu; 0: every force-closure label), cached by mesh and settings."""
    import trimesh

    from tracking_zoo.objects.annotation import AnnotationSettings, annotate
    from tracking_zoo.objects.grasp_quality import object_collision_points
    from tracking_zoo.objects.library import ObjectModel, mesh_hash
    from tracking_zoo.objects.references import contacts_in_object_frame

    mesh = trimesh.Trimesh(np.asarray(info.vertices, np.float64), np.asarray(info.faces, np.int64), process=False)
    model = ObjectModel(info.name, "oracle", mesh, np.zeros((len(mesh.vertices), 3), np.float32), info.symmetry)
    key = (mesh_hash(model), annotation_points, annotation_views, max_mu)
    if key not in _CACHE:
        settings = AnnotationSettings(num_points=annotation_points, num_views=annotation_views)
        group = annotate(model, settings).grasps(max_mu if max_mu > 0 else None)
        contacts = contacts_in_object_frame(group, mesh) if len(group) else np.zeros((0, 2, 3))
        _CACHE[key] = ObjectLabels(np.array(group.array), contacts, object_collision_points(info).astype(np.float64))
    return _CACHE[key]
