"""Simulation assets for the object library: a visual mesh and a coacd convex decomposition.

Both are cached under ``$TRACKING_ZOO_DATA/maniskill/assets/<mesh-sha>/`` (written to a temp
folder and renamed into place), so a decomposition runs once per mesh. Also the stand-in object
set ``primitives`` (trimesh primitives) used until the project's object library is installed.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracking_zoo.errors import DataError
from tracking_zoo.paths import data_root

FORMAT_VERSION = 1
#: Colours a texture is quantised to (one render material each; SAPIEN's minimal shader ignores vertex colours).
TEXTURE_COLOURS = 8


@dataclass(frozen=True)
class SimObject:
    """One object ready for the simulator.

    name: unique in the set; visual: path of a mesh with vertex colours; collisions: convex
    part files; visual_parts / part_colors: the surface split by quantised texture colour (one
    render material each); color: (3,) mean RGB in [0, 1]; height: (m) resting height;
    half_extent_xy, radius_xy: (m) the largest |x| or |y| and the largest horizontal distance of
    a vertex from the object's origin.
    """

    name: str
    visual: str
    collisions: tuple[str, ...]
    visual_parts: tuple[str, ...]
    part_colors: tuple[tuple[float, float, float], ...]
    color: tuple[float, float, float]
    height: float
    half_extent_xy: float
    radius_xy: float


@dataclass(frozen=True, eq=False)
class _Model:
    name: str
    mesh: object  # trimesh.Trimesh in metres, resting on z = 0
    vertex_colors: np.ndarray  # (V, 3) float32


def primitive_models() -> list[_Model]:
    """Eight graspable primitives (boxes, cylinders, prisms, an L block), deterministic."""
    import trimesh

    rng = np.random.default_rng(7)

    def rest(m: trimesh.Trimesh) -> trimesh.Trimesh:
        m = m.copy()
        lo, hi = m.bounds
        m.apply_translation([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])
        return m

    box = lambda x, y, z: trimesh.creation.box([x, y, z])  # noqa: E731
    shapes = {
        "box_tall": box(0.04, 0.05, 0.08),
        "box_flat": box(0.05, 0.09, 0.04),
        "cube": box(0.05, 0.05, 0.05),
        "cylinder_tall": trimesh.creation.cylinder(radius=0.022, height=0.09, sections=32),
        "cylinder_wide": trimesh.creation.cylinder(radius=0.03, height=0.05, sections=32),
        "prism_hex": trimesh.creation.cylinder(radius=0.028, height=0.06, sections=6),
        "prism_tri": trimesh.creation.cylinder(radius=0.035, height=0.05, sections=3),
        "l_block": trimesh.util.concatenate([box(0.09, 0.035, 0.04), box(0.035, 0.07, 0.04).apply_translation([-0.0275, 0.0175, 0])]),
    }
    models = []
    for name, mesh in shapes.items():
        if name == "l_block":
            mesh = _union(mesh)
        mesh = rest(mesh)
        base = rng.uniform(0.15, 0.9, size=3)
        # A texture: the base colour modulated along the mesh so that orientation is visible.
        v = np.asarray(mesh.vertices)
        shade = 0.6 + 0.4 * (v[:, 0] - v[:, 0].min()) / max(np.ptp(v[:, 0]), 1e-6)
        models.append(_Model(name, mesh, np.clip(base[None] * shade[:, None], 0, 1).astype(np.float32)))
    return models


def _union(mesh):
    import trimesh

    parts = mesh.split(only_watertight=False)
    try:
        return trimesh.boolean.union(list(parts), engine="manifold")
    except Exception:  # manifold3d missing: the concatenation still renders and decomposes
        return mesh


def load_models(spec: str) -> list:
    """Objects for ``spec``: "primitives", or anything ``tracking_zoo.objects.library.load_object_set`` takes."""
    if spec == "primitives":
        return primitive_models()
    try:
        from tracking_zoo.objects.library import load_object_set
    except ImportError as exc:
        raise DataError(
            f"executor.objects='{spec}' needs the object library (tracking_zoo.objects.library), which is not available "
            f"({exc}); use executor.objects=primitives"
        ) from None
    return list(load_object_set(spec))


def _mesh_sha(mesh, colors: np.ndarray) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(np.asarray(mesh.vertices, dtype=np.float64)).tobytes())
    h.update(np.ascontiguousarray(np.asarray(mesh.faces, dtype=np.int64)).tobytes())
    h.update(np.ascontiguousarray(np.asarray(colors, dtype=np.float32)).tobytes())
    h.update(f"v{FORMAT_VERSION}".encode())
    return h.hexdigest()[:16]


def prepare(model, coacd_threshold: float = 0.05, root: Path | None = None) -> SimObject:
    """Visual mesh and convex parts for one object model (``name``, ``mesh``, ``vertex_colors``); cached."""
    import trimesh

    mesh = model.mesh
    colors = np.asarray(model.vertex_colors, dtype=np.float32)
    folder = (root or data_root() / "maniskill" / "assets") / f"{_mesh_sha(mesh, colors)}-{coacd_threshold:g}"
    manifest = folder / "MANIFEST.json"
    if not manifest.exists():
        import coacd

        folder.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=folder.name + ".", dir=folder.parent))
        try:
            visual = trimesh.Trimesh(mesh.vertices, mesh.faces, vertex_colors=(colors * 255).astype(np.uint8), process=False)
            visual.export(tmp / "visual.glb")
            coacd.set_log_level("error")
            parts = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)), threshold=coacd_threshold)
            names = []
            for i, (v, f) in enumerate(parts):
                hull = trimesh.Trimesh(v, f).convex_hull
                name = f"part_{i:02d}.obj"
                hull.export(tmp / name)
                names.append(name)
            if not names:
                raise DataError(f"coacd gave no convex parts for object '{model.name}'")
            (tmp / "MANIFEST.json").write_text(json.dumps({"format_version": FORMAT_VERSION, "parts": names, "name": model.name}))
            try:
                os.rename(tmp, folder)
            except OSError:  # another process finished first
                shutil.rmtree(tmp, ignore_errors=True)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    try:
        info = json.loads(manifest.read_text())
    except (OSError, ValueError) as exc:
        raise DataError(f"corrupt asset cache {manifest}: {exc}; delete the folder to rebuild it") from None
    if "visual_parts" not in info:  # added to folders written before the colour split existed
        info["visual_parts"] = _colour_parts(mesh, colors, folder)
        tmp_manifest = folder / f".MANIFEST.{os.getpid()}.tmp"
        tmp_manifest.write_text(json.dumps(info))
        os.replace(tmp_manifest, manifest)
    lo, hi = np.asarray(mesh.bounds)
    return SimObject(
        name=model.name,
        visual=str(folder / "visual.glb"),
        collisions=tuple(str(folder / p) for p in info["parts"]),
        visual_parts=tuple(str(folder / p["file"]) for p in info["visual_parts"]),
        part_colors=tuple(tuple(float(c) for c in p["color"]) for p in info["visual_parts"]),
        color=tuple(float(c) for c in colors.mean(axis=0)),
        height=float(hi[2] - lo[2]),
        half_extent_xy=float(np.max(np.abs(np.asarray(mesh.vertices)[:, :2]))),
        radius_xy=float(np.max(np.linalg.norm(np.asarray(mesh.vertices)[:, :2], axis=1))),
    )


def _colour_parts(mesh, colors: np.ndarray, folder: Path) -> list[dict]:
    """Split the surface by face colour quantised to TEXTURE_COLOURS (k-means); writes visual_NN.obj."""
    import trimesh
    from scipy.cluster.vq import kmeans2

    face_rgb = np.asarray(colors, dtype=np.float64)[np.asarray(mesh.faces)].mean(axis=1)
    k = int(min(TEXTURE_COLOURS, len(np.unique(np.round(face_rgb, 3), axis=0))))
    if k <= 1:
        centres, labels = face_rgb.mean(axis=0, keepdims=True), np.zeros(len(face_rgb), int)
    else:
        centres, labels = kmeans2(face_rgb, k, seed=0, minit="++")
    out = []
    for j in range(len(centres)):
        faces = np.nonzero(labels == j)[0]
        if faces.size == 0:
            continue
        part = trimesh.Trimesh(mesh.vertices, np.asarray(mesh.faces)[faces], process=False)
        part.remove_unreferenced_vertices()
        name = f"visual_{j:02d}.obj"
        part.export(folder / name)
        out.append({"file": name, "color": [float(c) for c in np.clip(centres[j], 0, 1)]})
    return out
