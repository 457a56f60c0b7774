"""Mesh-to-mesh clearance between posed objects, for collision-free motion.

open3d's signed distance on each object's own (watertight) mesh, queried with
surface samples and hull vertices of the other object, in both directions.
"""

from __future__ import annotations

import numpy as np

from tracking_zoo.geometry import invert_pose

from ._fast import apply_pose


class Collider:
    """Clearance between pairs of objects given their world poses.

    meshes: one trimesh per body, in the body's own frame. ``clearance(i, j, Ti, Tj)``
    returns the smallest signed distance (m) found between the two surfaces
    (negative when they interpenetrate).
    """

    def __init__(self, meshes: list, samples: int = 160, seed: int = 0) -> None:
        import open3d as o3d
        import trimesh

        self._scenes = []
        self._points: list[np.ndarray] = []
        self._radius: list[float] = []
        self._centre: list[np.ndarray] = []
        for k, mesh in enumerate(meshes):
            scene = o3d.t.geometry.RaycastingScene()
            scene.add_triangles(
                o3d.t.geometry.TriangleMesh(
                    o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
                    o3d.core.Tensor(np.asarray(mesh.faces, np.int32)),
                )
            )
            self._scenes.append(scene)
            pts, _ = trimesh.sample.sample_surface(mesh, samples, seed=seed + k)
            hull = np.asarray(mesh.convex_hull.vertices)
            self._points.append(np.concatenate([pts, hull[:samples]]).astype(np.float64))
            c = 0.5 * (mesh.bounds[0] + mesh.bounds[1])
            self._centre.append(c)
            self._radius.append(float(np.linalg.norm(np.asarray(mesh.vertices) - c, axis=1).max()))

    def bounding_gap(self, i: int, j: int, Ti: np.ndarray, Tj: np.ndarray) -> float:
        """Lower bound (m) of the clearance from bounding spheres."""
        ci = Ti[:3, :3] @ self._centre[i] + Ti[:3, 3]
        cj = Tj[:3, :3] @ self._centre[j] + Tj[:3, 3]
        return float(np.linalg.norm(ci - cj) - self._radius[i] - self._radius[j])

    def _one_way(self, i: int, j: int, Ti: np.ndarray, Tj: np.ndarray) -> float:
        import open3d as o3d

        pts = apply_pose(invert_pose(Tj) @ Ti, self._points[i]).astype(np.float32)
        sd = self._scenes[j].compute_signed_distance(o3d.core.Tensor(pts)).numpy()
        return float(sd.min())

    def clearance(self, i: int, j: int, Ti: np.ndarray, Tj: np.ndarray, cutoff: float = 0.05) -> float:
        """Smallest surface distance (m, < 0 inside); ``cutoff`` or more when the spheres are far apart."""
        gap = self.bounding_gap(i, j, Ti, Tj)
        if gap > cutoff:
            return gap
        return min(self._one_way(i, j, Ti, Tj), self._one_way(j, i, Tj, Ti))
