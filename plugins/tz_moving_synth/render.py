"""Ray-cast rendering (open3d) with surface textures, a depth-sensor noise model, and cloud sampling.

The renderer returns per-pixel depth, object id (0 = table, -1 = nothing),
colour and camera-frame points; :func:`sensor_noise` turns a clean depth map
into a noisy one (Gaussian noise growing with depth, dropout on depth edges and
grazing surfaces, random holes); :func:`make_cloud` crops to the workspace and
samples a fixed number of points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._fast import apply_pose as transform_points

from .camera import camera_rays

TABLE_HALF = (0.6, 0.45)  # m, half extents of the table top
TABLE_THICKNESS = 0.03
LIGHT_DIR = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])  # world frame, towards the light
WORKSPACE = np.array([[-0.32, -0.32, -0.01], [0.32, 0.32, 0.35]])  # default world-frame crop box, m


@dataclass
class RenderResult:
    """One rendered view, per pixel (H, W): depth float32 m (inf where nothing), ids int32 (0 table,
    -1 nothing), geometry int32 (0 table, k + 1 for the k-th model, -1 nothing), primitive ids int64,
    uvs (H, W, 2) float32 barycentric (u, v), normals (H, W, 3) float32 in the camera frame, facing it."""

    depth: np.ndarray
    ids: np.ndarray
    geometry: np.ndarray
    primitives: np.ndarray
    uvs: np.ndarray
    normals: np.ndarray


def _table_mesh():
    import trimesh

    box = trimesh.creation.box((2 * TABLE_HALF[0], 2 * TABLE_HALF[1], TABLE_THICKNESS))
    box.apply_translation([0, 0, -TABLE_THICKNESS / 2])
    return box


def table_colors(xy: np.ndarray) -> np.ndarray:
    """Procedural wood-like table texture (N, 3) in [0, 1] at world positions xy (N, 2)."""
    x, y = xy[:, 0], xy[:, 1]
    grain = 0.5 + 0.5 * np.sin(60.0 * x + 4.0 * np.sin(7.0 * y) + 2.0 * np.sin(23.0 * y))
    base = np.array([0.55, 0.42, 0.30])
    return np.clip(base[None] * (0.8 + 0.25 * grain[:, None]), 0.0, 1.0)


class Renderer:
    """Renders posed objects on the table from a pinhole camera.

    models: objects with ``mesh`` (trimesh, object frame) and ``colors_at(face_ids, bary)``;
    object_ids: their ids (> 0); K (3, 3), width, height in pixels.
    """

    def __init__(self, models: list, object_ids: list[int], K: np.ndarray, width: int, height: int) -> None:
        self.models = models
        self.object_ids = np.asarray(object_ids, dtype=np.int32)
        self.K = K
        self.width, self.height = width, height
        self.rays_cam = camera_rays(K, width, height).reshape(-1, 3)
        self._table = _table_mesh()
        self._verts = [np.asarray(m.mesh.vertices, np.float64) for m in models]
        self._faces = [np.asarray(m.mesh.faces, np.int32) for m in models]

    def render(self, world_from_objects: np.ndarray, camera_pose: np.ndarray) -> RenderResult:
        """Cast one ray per pixel with objects at world_from_objects (K, 4, 4), camera_pose (4, 4) world-from-camera."""
        import open3d as o3d

        scene = o3d.t.geometry.RaycastingScene()
        # Geometry is added in the camera frame so that rays start at the origin.
        cam_from_world = np.linalg.inv(camera_pose)
        meshes = [(transform_points(cam_from_world, np.asarray(self._table.vertices)), np.asarray(self._table.faces, np.int32))]
        meshes += [(transform_points(cam_from_world @ T, v), f) for T, v, f in zip(world_from_objects, self._verts, self._faces)]
        for v, f in meshes:
            scene.add_triangles(o3d.t.geometry.TriangleMesh(o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(f)))
        self._scene = scene
        rays = np.zeros((len(self.rays_cam), 6), np.float32)
        rays[:, 3:] = self.rays_cam
        ans = scene.cast_rays(o3d.core.Tensor(rays))
        depth = ans["t_hit"].numpy()  # rays have z = 1 in the camera frame: t_hit is the depth
        hit = np.isfinite(depth)
        geom = np.where(hit, ans["geometry_ids"].numpy().astype(np.int32), -1)
        lut = np.concatenate([[-1, 0], self.object_ids]).astype(np.int32)
        ids = lut[geom + 1]
        n = ans["primitive_normals"].numpy()
        n *= np.where(np.einsum("ni,ni->n", n, self.rays_cam) > 0, -1.0, 1.0).astype(np.float32)[:, None]
        H, W = self.height, self.width
        return RenderResult(
            depth=depth.reshape(H, W).astype(np.float32),
            ids=ids.reshape(H, W),
            geometry=geom.reshape(H, W),
            primitives=ans["primitive_ids"].numpy().astype(np.int64).reshape(H, W),
            uvs=ans["primitive_uvs"].numpy().reshape(H, W, 2),
            normals=n.reshape(H, W, 3),
        )

    def first_hits(self, points_cam: np.ndarray) -> np.ndarray:
        """(N,) distance from the camera centre to the first surface on the ray through each camera-frame
        point (N, 3), in the scene of the last :meth:`render` (noise-free); inf where nothing is hit."""
        import open3d as o3d

        p = np.asarray(points_cam, np.float64).reshape(-1, 3)
        if len(p) == 0:
            return np.zeros(0)
        n = np.linalg.norm(p, axis=1)
        rays = np.zeros((len(p), 6), np.float32)
        rays[:, 3:] = p / np.maximum(n, 1e-12)[:, None]
        return self._scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy().astype(np.float64)

    def colors(self, r: RenderResult, pixels: np.ndarray, camera_pose: np.ndarray) -> np.ndarray:
        """Shaded colours (N, 3) float32 in [0, 1] at flat pixel indices (N,) of a render.

        The object's texture (fixed to its surface) or the table's, times a Lambertian term for
        a fixed light; black where nothing was hit.
        """
        geom = r.geometry.reshape(-1)[pixels]
        depth = r.depth.reshape(-1)[pixels].astype(np.float64)
        out = np.zeros((len(pixels), 3), np.float64)
        table = geom == 0
        if table.any():
            world = transform_points(camera_pose, self.rays_cam[pixels[table]] * depth[table, None])
            out[table] = table_colors(world[:, :2])
        prim = r.primitives.reshape(-1)[pixels]
        uv = r.uvs.reshape(-1, 2)[pixels]
        for k, model in enumerate(self.models):
            sel = geom == k + 1
            if sel.any():
                bary = np.stack([1 - uv[sel, 0] - uv[sel, 1], uv[sel, 0], uv[sel, 1]], axis=1)
                out[sel] = model.colors_at(prim[sel], bary)
        n_world = r.normals.reshape(-1, 3)[pixels].astype(np.float64) @ camera_pose[:3, :3].T
        shade = 0.55 + 0.45 * np.clip(n_world @ LIGHT_DIR, 0.0, 1.0)
        out *= shade[:, None]
        out[geom < 0] = 0.0
        return np.clip(out, 0.0, 1.0).astype(np.float32)

    def image(self, r: RenderResult, camera_pose: np.ndarray) -> np.ndarray:
        """Full colour image (H, W, 3) uint8 of a render (for pictures)."""
        cols = self.colors(r, np.arange(self.width * self.height), camera_pose)
        return (cols.reshape(self.height, self.width, 3) * 255 + 0.5).astype(np.uint8)


@dataclass
class NoiseSettings:
    """Depth-sensor noise: sigma(z) = a + b (z - z0)^2 (structured-light style), dropouts, holes."""

    enabled: bool = True
    a: float = 0.0012
    b: float = 0.0019
    z0: float = 0.4
    edge_jump: float = 0.012  # m: depth step that marks an edge
    edge_dropout: float = 0.6
    grazing_cos: float = 0.15  # surfaces seen at a grazing angle below this cosine are dropped...
    grazing_dropout: float = 0.7  # ...with this probability
    holes: float = 3.0  # mean number of hole blobs per frame
    color_sigma: float = 0.01


def sensor_noise(r: RenderResult, rays_cam: np.ndarray, s: NoiseSettings, rng: np.random.Generator) -> np.ndarray:
    """Noisy depth (H, W) float32 (inf = no return) from a clean render; rays_cam (H*W, 3) with z = 1."""
    depth = r.depth.astype(np.float64).copy()
    if not s.enabled:
        return depth.astype(np.float32)
    H, W = depth.shape
    valid = np.isfinite(depth)
    filled = np.where(valid, depth, 10.0)
    jump = np.zeros_like(depth)
    jump[:, 1:] = np.maximum(jump[:, 1:], np.abs(np.diff(filled, axis=1)))
    jump[:, :-1] = np.maximum(jump[:, :-1], np.abs(np.diff(filled, axis=1)))
    jump[1:] = np.maximum(jump[1:], np.abs(np.diff(filled, axis=0)))
    jump[:-1] = np.maximum(jump[:-1], np.abs(np.diff(filled, axis=0)))
    drop = (jump > s.edge_jump) & (rng.random(depth.shape) < s.edge_dropout)
    view = rays_cam.reshape(H, W, 3)
    cosang = np.abs(np.einsum("hwi,hwi->hw", r.normals, view)) / np.linalg.norm(view, axis=-1)
    drop |= (cosang < s.grazing_cos) & (rng.random(depth.shape) < s.grazing_dropout)
    scale = W / 640.0
    vv, uu = np.mgrid[0:H, 0:W]
    for _ in range(rng.poisson(s.holes)):
        cu, cv = rng.uniform(0, W), rng.uniform(0, H)
        ru, rv = rng.uniform(2, 9, size=2) * scale
        drop |= ((uu - cu) / ru) ** 2 + ((vv - cv) / rv) ** 2 < 1.0
    sigma = s.a + s.b * (depth - s.z0) ** 2
    noisy = depth + np.where(valid, sigma, 0.0) * rng.standard_normal(depth.shape)
    noisy[drop | ~valid] = np.inf
    return noisy.astype(np.float32)


def make_cloud(
    noisy_depth: np.ndarray,
    r: RenderResult,
    renderer: Renderer,
    camera_pose: np.ndarray,
    num_points: int,
    rng: np.random.Generator,
    color_sigma: float = 0.0,
    workspace: np.ndarray = WORKSPACE,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Back-project the noisy depth, crop to ``workspace`` ((2, 3) world-frame box), sample ``num_points``.

    Returns points (N, 3) float32 camera frame, colors (N, 3) float32 in [0, 1], object ids (N,)
    int64 (0 = table). Sampling is without replacement when enough points exist, else all points
    plus random repeats (graspnet-baseline's rule). Points keep the pixel order.
    """
    d = noisy_depth.reshape(-1).astype(np.float64)
    valid = np.nonzero(np.isfinite(d))[0]
    pts = renderer.rays_cam[valid] * d[valid, None]
    world = transform_points(camera_pose, pts)
    inside = np.all((world >= workspace[0]) & (world <= workspace[1]), axis=1)
    idx = valid[inside]
    pts = pts[inside]
    if len(idx) == 0:
        raise RuntimeError("the rendered cloud is empty after the workspace crop")
    if len(idx) >= num_points:
        pick = np.sort(rng.choice(len(idx), num_points, replace=False))
    else:
        pick = np.concatenate([np.arange(len(idx)), np.sort(rng.choice(len(idx), num_points - len(idx), replace=True))])
    cols = renderer.colors(r, idx[pick], camera_pose).astype(np.float64)
    if color_sigma > 0:
        cols = cols + color_sigma * rng.standard_normal(cols.shape)
    ids = r.ids.reshape(-1)[idx[pick]].astype(np.int64)
    ids[ids < 0] = 0
    return pts[pick].astype(np.float32), np.clip(cols, 0, 1).astype(np.float32), ids
