"""A minimal depth-camera renderer for object scenes on a table (open3d ray casting).

Used by the detector benchmark and by tests that need a realistic partial cloud; the benchmark
dataset has its own renderer. Camera conventions: :mod:`tracking_zoo.conventions` (OpenCV).
"""

from __future__ import annotations

import numpy as np

from ..geometry import invert_pose, make_pose, transform_points
from .library import ObjectModel

TABLE_HALF = 0.5  # m, half side of the square table top
TABLE_COLOR = (0.55, 0.5, 0.45)


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray = np.array([0.0, 0.0, 1.0])) -> np.ndarray:
    """World-from-camera pose (4, 4) of an OpenCV camera at ``eye`` looking at ``target``."""
    eye, target = np.asarray(eye, dtype=np.float64), np.asarray(target, dtype=np.float64)
    z = target - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-6:  # looking straight down: any right vector
        x = np.cross(z, np.array([0.0, 1.0, 0.0]))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return make_pose(np.stack([x, y, z], axis=1), eye)


def intrinsics(width: int, height: int, fov_deg: float) -> np.ndarray:
    """(3, 3) pinhole intrinsics with a horizontal field of view ``fov_deg``."""
    f = (width / 2) / np.tan(np.deg2rad(fov_deg) / 2)
    return np.array([[f, 0, width / 2], [0, f, height / 2], [0, 0, 1.0]])


def render_cloud(
    objects: list[ObjectModel],
    poses_world: list[np.ndarray],
    camera_pose: np.ndarray,
    K: np.ndarray,
    size: tuple[int, int] = (640, 360),
    num_points: int | None = 20000,
    rng: np.random.Generator | None = None,
    noise: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cast one ray per pixel at objects (world poses (4, 4)) on a table at z = 0.

    Returns camera-frame points (N, 3) float32, colours (N, 3) float32 and object indices (N,)
    int64 (i + 1 for objects[i], 0 for the table), randomly subsampled to ``num_points``.
    """
    import open3d as o3d
    import trimesh

    from .contacts import cast, raycasting_scene

    meshes = [trimesh.Trimesh(transform_points(T, o.mesh.vertices), o.mesh.faces, process=False)
              for o, T in zip(objects, poses_world)]
    table = trimesh.creation.box(extents=(2 * TABLE_HALF, 2 * TABLE_HALF, 0.02))
    table.apply_translation([0, 0, -0.01])
    scene = raycasting_scene(meshes + [table])
    width, height = size
    rays = o3d.t.geometry.RaycastingScene.create_rays_pinhole(
        o3d.core.Tensor(np.asarray(K, dtype=np.float64)), o3d.core.Tensor(invert_pose(camera_pose)), width, height
    ).numpy().reshape(-1, 6)
    t_hit, _, gid = cast(scene, rays[:, :3], rays[:, 3:])
    hit = np.isfinite(t_hit)
    rays, t_hit, gid = rays[hit], t_hit[hit], gid[hit]
    if num_points is not None and len(t_hit) > num_points:
        rng = np.random.default_rng(0) if rng is None else rng
        sel = np.sort(rng.choice(len(t_hit), num_points, replace=False))
        rays, t_hit, gid = rays[sel], t_hit[sel], gid[sel]
    world = rays[:, :3] + t_hit[:, None] * rays[:, 3:]
    # Colours: recast against each object's own mesh is costly; use the hit's nearest vertex colour.
    colors = np.tile(np.asarray(TABLE_COLOR, dtype=np.float32), (len(world), 1))
    ids = np.zeros(len(world), np.int64)
    for i, (o, m) in enumerate(zip(objects, meshes)):
        on = gid == i
        if on.any():
            _, vid = m.kdtree.query(world[on])
            colors[on] = o.vertex_colors[vid]
            ids[on] = i + 1
    pts = transform_points(invert_pose(camera_pose), world)
    if noise > 0:
        pts = pts + (rng or np.random.default_rng(0)).normal(scale=noise, size=pts.shape)
    return pts.astype(np.float32), colors, ids
