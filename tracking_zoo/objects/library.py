"""Object sets: procedural (``seen`` / ``similar`` / ``novel`` / ``train``) or a folder of meshes.

Splits follow GraspNet's idea:

* ``seen``: the training families with parameters drawn from the training ranges;
* ``train``: the same families and ranges, drawn with another seed (the training stream);
* ``similar``: the training families with parameters outside the training ranges;
* ``novel``: families never used in training (L- and T-shapes, bananas, dumbbells, rings).

Every object is watertight, in metres, resting on z = 0 and centred in x/y, with a
per-vertex texture that reveals its orientation and a record of its shape symmetry.
"""

from __future__ import annotations

import functools
import hashlib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DataError, DataWarning
from ..frames import ObjectInfo, Symmetry
from ..paths import resolve_path
from .repair import repair_mesh
from .shapes import FAMILIES, NOVEL_FAMILIES, TRAIN_FAMILIES, place_in_object_frame, symmetry_for
from .texture import orientation_texture

#: Longest mesh edge after subdivision (m): fine enough for the texture and the collision points.
MAX_EDGE = 0.006
MESH_SUFFIXES = (".obj", ".stl", ".ply", ".glb")

#: name -> (seed, parameter box, families, objects per family)
PROCEDURAL_SETS: dict[str, tuple[int, str, tuple[str, ...], int]] = {
    "seen": (0, "seen", TRAIN_FAMILIES, 3),
    "similar": (2, "similar", TRAIN_FAMILIES, 2),
    "novel": (3, "seen", NOVEL_FAMILIES, 3),
    "train": (1, "seen", TRAIN_FAMILIES, 4),
}


@dataclass(frozen=True, eq=False)
class ObjectModel:
    """One object: a watertight trimesh in metres in its own frame (identity pose = resting on
    z = 0, centred in x/y), a texture fixed to its surface and its shape symmetry.

    ``vertex_colors`` is (V, 3) float32 in [0, 1], one per mesh vertex.
    """

    name: str
    family: str
    mesh: object  # trimesh.Trimesh
    vertex_colors: np.ndarray
    symmetry: Symmetry

    def info(self) -> ObjectInfo:
        """The light :class:`ObjectInfo` (name, vertices (V, 3), faces (F, 3), symmetry)."""
        return ObjectInfo(
            self.name, np.asarray(self.mesh.vertices, dtype=np.float64).copy(),
            np.asarray(self.mesh.faces, dtype=np.int64).copy(), self.symmetry,
        )

    def colors_at(self, face_ids: np.ndarray, barycentric: np.ndarray) -> np.ndarray:
        """Surface colours (N, 3) float32 at face ids (N,) and barycentric coords (N, 3).

        With open3d's ray casting: ``barycentric = (1 - u - v, u, v)`` from ``primitive_uvs``.
        """
        faces = np.asarray(self.mesh.faces)[np.asarray(face_ids, dtype=np.int64)]
        bary = np.asarray(barycentric, dtype=np.float32)
        return np.einsum("nk,nkc->nc", bary, self.vertex_colors[faces]).astype(np.float32)

    def __repr__(self) -> str:
        return f"ObjectModel({self.name!r}, {len(self.mesh.vertices)} vertices, symmetry={self.symmetry.kind})"


def mesh_hash(obj: ObjectModel) -> str:
    """Hex sha256 (first 16 chars) of the mesh's vertices and faces: the annotation cache key."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(obj.mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(obj.mesh.faces, dtype=np.int64).tobytes())
    return h.hexdigest()[:16]


def _finish(mesh, what: str):
    """Subdivide to MAX_EDGE, merge vertices, orient outward; raise DataError if not watertight."""
    import trimesh

    v, f = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge=MAX_EDGE, max_iter=12)
    out = trimesh.Trimesh(v, f, process=True)
    out.merge_vertices()
    if not out.is_watertight:
        raise DataError(f"{what}: mesh is not watertight after subdivision")
    trimesh.repair.fix_normals(out)
    if out.volume <= 0:
        out.invert()
    return out


def make_procedural(family: str, params: dict[str, float], name: str, texture_seed: int) -> ObjectModel:
    """Build one procedural object of ``family`` with ``params`` (see :mod:`.shapes`)."""
    fam = FAMILIES[family]
    mesh = place_in_object_frame(fam.build(params))
    mesh = _finish(mesh, f"procedural object {name}")
    colors = orientation_texture(mesh.vertices, np.random.default_rng(texture_seed))
    return ObjectModel(name, family, mesh, colors, symmetry_for(fam.symmetry, mesh))


@functools.lru_cache(maxsize=8)
def _procedural_set(spec: str) -> tuple[ObjectModel, ...]:
    seed, box, families, per_family = PROCEDURAL_SETS[spec]
    objects = []
    for fi, family in enumerate(families):
        for i in range(per_family):
            rng = np.random.default_rng([seed, fi, i])
            params = FAMILIES[family].sample(rng, box)
            objects.append(make_procedural(family, params, f"{family}_{i:02d}", int(rng.integers(2**31))))
    return tuple(objects)


def load_object_set(spec: str, min_objects: int = 1) -> list[ObjectModel]:
    """Objects of a set: "seen" | "similar" | "novel" | "train" (procedural, deterministic) or a
    path to a folder of .obj / .stl / .ply / .glb meshes in metres.

    Folder meshes are repaired where a robust method can (:mod:`.repair`) and placed on z = 0,
    centred in x/y. Files that stay broken are skipped with one :class:`DataWarning` naming each
    file and why; a :class:`DataError` when fewer than ``min_objects`` usable meshes remain.
    """
    if spec in PROCEDURAL_SETS:
        return list(_procedural_set(spec))
    path = resolve_path(spec, base=Path.cwd())
    if not path.exists():
        raise DataError(
            f"object set '{spec}' is neither one of {', '.join(PROCEDURAL_SETS)} nor an existing folder"
        )
    if not path.is_dir():
        raise DataError(f"object set '{spec}' must be a folder of mesh files ({', '.join(MESH_SUFFIXES)})")
    files = sorted(p for p in path.iterdir() if p.suffix.lower() in MESH_SUFFIXES)
    if not files:
        raise DataError(f"object folder {path} holds no mesh files ({', '.join(MESH_SUFFIXES)})")
    stamp = tuple((p.name, p.stat().st_size, p.stat().st_mtime_ns) for p in files)
    models, skipped = _folder_set(str(path), stamp)
    reasons = "; ".join(skipped)
    if len(models) < max(min_objects, 1):
        raise DataError(
            f"object folder {path}: only {len(models)} of {len(files)} meshes are usable, and the split needs "
            f"at least {max(min_objects, 1)}. Skipped: {reasons}"
        )
    if skipped:
        warnings.warn(f"object folder {path}: skipped {len(skipped)} of {len(files)} meshes that could not be "
                      f"repaired: {reasons}", DataWarning, stacklevel=2)
    return list(models)


@functools.lru_cache(maxsize=4)
def _folder_set(folder: str, stamp: tuple) -> tuple[tuple[ObjectModel, ...], tuple[str, ...]]:
    """(usable models, "file: why" per skipped file) of a folder; ``stamp`` (names, sizes, mtimes) keys the cache."""
    models, skipped = [], []
    for name, _, _ in stamp:
        try:
            models.append(load_mesh_file(Path(folder) / name))
        except DataError as exc:
            skipped.append(f"{name}: {str(exc).removeprefix(str(Path(folder) / name) + ': ')}")
    return tuple(models), tuple(skipped)


def load_mesh_file(path: str | Path) -> ObjectModel:
    """Read one mesh file in metres as an :class:`ObjectModel` (symmetry "none"), repairing or rejecting it."""
    import trimesh

    path = Path(path)
    try:
        loaded = trimesh.load(path, force="mesh", process=True)
    except Exception as exc:  # trimesh raises many types for corrupt files
        raise DataError(f"{path}: cannot read mesh ({type(exc).__name__}: {exc})") from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise DataError(f"{path}: holds no triangles")
    mesh = loaded
    if not np.all(np.isfinite(mesh.vertices)):
        raise DataError(f"{path}: vertices contain NaN or inf")
    extent = float(mesh.extents.max())
    if extent > 1.0:
        raise DataError(f"{path}: largest extent is {extent:.1f}, too large for metres (millimetres?)")
    if extent < 0.005:
        raise DataError(f"{path}: largest extent is {extent * 1000:.2f} mm, too small to grasp")
    mesh, _ = repair_mesh(mesh, str(path))
    place_in_object_frame(mesh)
    mesh = _finish(mesh, str(path))
    seed = int.from_bytes(hashlib.sha256(path.name.encode()).digest()[:4], "little")
    colors = orientation_texture(mesh.vertices, np.random.default_rng(seed))
    return ObjectModel(path.stem, "mesh", mesh, colors, Symmetry("none"))
