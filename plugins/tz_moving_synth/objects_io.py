"""Bridge to :mod:`tracking_zoo.objects`: models of a split, their annotations, scene objects."""

from __future__ import annotations

import numpy as np

from tracking_zoo.errors import DataError


def annotation_settings(cfg):
    """The AnnotationSettings a config asks for."""
    from tracking_zoo.objects.annotation import AnnotationSettings

    return AnnotationSettings(num_points=int(cfg.annotation_points), num_views=int(cfg.annotation_views))


def models_by_name(spec: str, min_objects: int = 1) -> dict:
    """{name: ObjectModel} of an object set (``load_object_set``; refused below ``min_objects``)."""
    from tracking_zoo.objects.library import load_object_set

    return {m.name: m for m in load_object_set(spec, min_objects)}


def objects_needed(sc: dict) -> int:
    """Distinct objects a split's scenes need: ``min_objects`` for mixed scenes, one for identical ones."""
    return 1 if sc.get("scene_type") in ("identical", "crossing") else int(sc["min_objects"])


def scene_objects_for(manifest: dict, where: str, object_ids: np.ndarray, object_names: list[str],
                      poses: np.ndarray) -> list:
    """SceneObjects (with annotations) of one frame of a stored sequence.

    manifest: the split's MANIFEST.json (read by the caller, ``where`` names it in errors);
    object_ids (K,) and object_names (K,) of the sequence; poses (K, 4, 4) camera-from-object.
    """
    from tracking_zoo.objects.annotation import AnnotationSettings, annotate
    from tracking_zoo.objects.library import mesh_hash
    from tracking_zoo.objects.scene_labels import SceneObject

    models = models_by_name(manifest["object_set"])
    cfg = manifest["config"]
    settings = AnnotationSettings(num_points=int(cfg["annotation_points"]), num_views=int(cfg["annotation_views"]))
    out = []
    for k, (oid, name) in enumerate(zip(object_ids, object_names)):
        model = models.get(name)
        if model is None or mesh_hash(model) != manifest["objects"][name]["mesh_hash"]:
            raise DataError(
                f"{where}: object '{name}' of set '{manifest['object_set']}' no longer matches the stored mesh"
            )
        out.append(SceneObject(int(oid), model, annotate(model, settings), np.asarray(poses[k])))
    return out
