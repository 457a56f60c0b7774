"""Repair of a user's meshes: trimesh's own repair, then a voxel remesh with manifold3d.

A mesh from a scanner or a download is often not watertight (holes, non-manifold
edges, stray sheets). :func:`repair_mesh` tries, in order:

1. trimesh's repair: merge duplicate vertices, fill triangle / quad holes, fix normals;
2. a voxel remesh: voxelise the surface (``VOXELS`` cells across the largest extent),
   thicken it by ``CLOSE_VOXELS`` cells so that gaps close,
   fill the inside and thin it back, and extract the surface of the signed distance to that solid with
   manifold3d's ``level_set`` (marching tetrahedra: always manifold). The result
   keeps the mesh's position and size (checked to within ``SIZE_TOL`` cells per axis).

What stays broken raises :class:`~tracking_zoo.errors.DataError` naming the file and why.
"""

from __future__ import annotations

import numpy as np

from ..errors import DataError

#: Voxel cells across the mesh's largest extent in the remesh (the pitch is extent / VOXELS).
VOXELS = 40
#: Gaps up to about twice this many cells are closed before the inside is filled.
CLOSE_VOXELS = 4
#: The remeshed solid must hold this many times more cells than the surface alone (else it is a sheet).
MIN_INSIDE_RATIO = 1.5
#: Triangle size of the remesh, in cells.
EDGE_CELLS = 2.0
#: The surface voxels straddle the true surface: the level set half a cell inside keeps the size.
SURFACE_LEVEL = 0.5
#: Allowed change of each extent by the remesh, in cells.
SIZE_TOL = 2.0


def repair_mesh(mesh, what: str) -> tuple[object, str]:
    """Return (a watertight trimesh, the method used: "none", "trimesh", "voxel remesh").

    Takes a ``trimesh.Trimesh`` in metres (modified in place by trimesh's repair); raises
    DataError naming ``what`` when neither method gives a watertight mesh of the same size.
    """
    import trimesh

    if mesh.is_watertight:
        return mesh, "none"
    mesh.merge_vertices()
    trimesh.repair.fill_holes(mesh)
    trimesh.repair.fix_normals(mesh)
    if mesh.is_watertight:
        return mesh, "trimesh"
    return voxel_remesh(mesh, what), "voxel remesh"


def voxel_remesh(mesh, what: str):
    """A watertight trimesh of the solid a (possibly broken) surface encloses; same frame and size."""
    import manifold3d
    import trimesh
    from scipy import ndimage

    extents = np.asarray(mesh.extents, dtype=np.float64)
    pitch = float(extents.max()) / VOXELS
    surface = mesh.voxelized(pitch)
    pad = CLOSE_VOXELS + 2
    shell = np.pad(surface.matrix, pad)
    ball = ndimage.generate_binary_structure(3, 1)
    # Thicken the shell until gaps close, fill what it encloses, then thin it back (the size returns).
    thick = ndimage.binary_dilation(shell, ball, iterations=CLOSE_VOXELS)
    solid = ndimage.binary_erosion(ndimage.binary_fill_holes(thick), ball, iterations=CLOSE_VOXELS, border_value=0)
    solid |= shell
    if solid.sum() < MIN_INSIDE_RATIO * shell.sum():
        raise DataError(f"{what}: an open surface with no inside to fill (holes wider than "
                        f"{2 * CLOSE_VOXELS * pitch * 1000:.0f} mm, or a sheet)")
    # Signed distance in cells (> 0 inside), sampled trilinearly at manifold3d's grid points
    # (a Python callback per point: plain lists are several times faster than numpy per call).
    sdf = ndimage.distance_transform_edt(solid) - ndimage.distance_transform_edt(~solid)
    nx, ny, nz = sdf.shape
    flat = sdf.astype(np.float64).ravel().tolist()
    ox, oy, oz = (surface.transform[:3, 3] - pad * pitch).tolist()  # world position of cell (0, 0, 0)
    inv = 1.0 / pitch

    def field(x: float, y: float, z: float) -> float:
        cx, cy, cz = (x - ox) * inv, (y - oy) * inv, (z - oz) * inv
        i, j, k = int(cx), int(cy), int(cz)
        if cx < 0 or cy < 0 or cz < 0 or i >= nx - 1 or j >= ny - 1 or k >= nz - 1:
            return -float(pad)  # outside the grid: outside the solid
        fx, fy, fz = cx - i, cy - j, cz - k
        b = (i * ny + j) * nz + k
        dy, dx = nz, ny * nz
        c00 = flat[b] * (1 - fz) + flat[b + 1] * fz
        c01 = flat[b + dy] * (1 - fz) + flat[b + dy + 1] * fz
        c10 = flat[b + dx] * (1 - fz) + flat[b + dx + 1] * fz
        c11 = flat[b + dx + dy] * (1 - fz) + flat[b + dx + dy + 1] * fz
        return (c00 * (1 - fy) + c01 * fy) * (1 - fx) + (c10 * (1 - fy) + c11 * fy) * fx

    origin = np.array([ox, oy, oz])
    shape = np.array(sdf.shape) - 1
    lo, hi = origin, origin + shape * pitch
    solid_m = manifold3d.Manifold.level_set(field, [*lo, *hi], edge_length=EDGE_CELLS * pitch, level=SURFACE_LEVEL)
    if solid_m.is_empty():
        raise DataError(f"{what}: the voxel remesh is empty")
    out_mesh = solid_m.to_mesh()
    out = trimesh.Trimesh(np.asarray(out_mesh.vert_properties)[:, :3], np.asarray(out_mesh.tri_verts), process=True)
    if not out.is_watertight:
        raise DataError(f"{what}: the voxel remesh is not watertight")
    grown = np.abs(np.asarray(out.extents) - extents) / pitch
    if np.any(grown > SIZE_TOL):
        raise DataError(f"{what}: the voxel remesh changed the size by {grown.max():.1f} cells "
                        f"(extents {np.round(extents, 4).tolist()} m -> {np.round(out.extents, 4).tolist()} m)")
    if out.volume < 0:
        out.invert()
    return out
