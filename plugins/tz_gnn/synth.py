"""The plugin's own training-window generator (``train.data=own`` / ``own_antipodal``).

The first phases of the shipped checkpoint trained on these windows, made with
trimesh primitives and open3d raycasting, before the ``moving_synth`` training
stream (``stream_windows.py``, the default) existed. One *window* is L frames of one scene: the reference frame 0 and
L-1 later frames (the last one is "current"); objects move rigidly on the
table between them (independently or all together), the camera is fixed.

Per frame it returns the observed cloud (camera frame, colours), and a set of
"detected" grasps from a simple antipodal sampler (a visible surface point, the
opposite surface along the inward normal, closing along the normal, approach
from the camera side), each with its object id. Ground truth (object poses)
is used only for the correspondence labels and the refinement targets.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FORMAT_VERSION = "gnn-synth-1"  # primitives + the built-in antipodal-style sampler
FORMAT_VERSION_LIBRARY = "gnn-synth-2"  # the object library's "train" set + the antipodal detector
IMAGE_W, IMAGE_H = 224, 168
FOCAL = 200.0
LIB_W, LIB_H, LIB_FOCAL = 320, 180, 228.5  # 70 deg horizontal field of view, as moving_synth


@dataclass
class SynthFrame:
    """points/colors (N, 3) float32 camera frame; grasp_R (M, 3, 3), grasp_t (M, 3); grasp_obj (M,) int;
    obj_poses {id: (4, 4) camera-from-object}; camera_pose (4, 4) world-from-camera; the detector's
    seed_features (M, C) and global_feature (C,) when it gives them (else None)."""

    points: np.ndarray
    colors: np.ndarray
    grasp_R: np.ndarray
    grasp_t: np.ndarray
    grasp_obj: np.ndarray
    obj_poses: dict
    camera_pose: np.ndarray
    seed_features: np.ndarray | None = None
    global_feature: np.ndarray | None = None


def _random_mesh(rng: np.random.Generator):
    import trimesh

    kind = rng.choice(["box", "cylinder", "capsule", "ellipsoid", "hull"])
    if kind == "box":
        m = trimesh.creation.box(extents=rng.uniform(0.03, 0.11, 3))
    elif kind == "cylinder":
        m = trimesh.creation.cylinder(radius=rng.uniform(0.02, 0.045), height=rng.uniform(0.05, 0.14), sections=24)
    elif kind == "capsule":
        m = trimesh.creation.capsule(height=rng.uniform(0.03, 0.08), radius=rng.uniform(0.015, 0.035), count=[12, 12])
    elif kind == "ellipsoid":
        m = trimesh.creation.icosphere(subdivisions=2)
        m.apply_scale(rng.uniform(0.02, 0.05, 3))
    else:
        m = trimesh.convex.convex_hull(rng.normal(size=(14, 3)) * rng.uniform(0.015, 0.04, 3))
    if rng.random() < 0.5:  # lie some shapes on their side
        m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    m.apply_translation(-m.bounds.mean(0))
    m.apply_translation([0, 0, -m.bounds[0, 2]])  # resting on z = 0 in its own frame
    return m


def _face_colours(mesh, rng: np.random.Generator) -> np.ndarray:
    """(F, 3) colours: a base colour with a stripe pattern fixed to the object's frame."""
    c = mesh.triangles_center
    base = rng.uniform(0.1, 0.9, 3)
    d = rng.normal(size=3)
    d /= np.linalg.norm(d)
    stripes = np.sin(c @ d * rng.uniform(60, 200) + rng.uniform(0, 6.3))[:, None]
    return np.clip(base + rng.uniform(0.05, 0.3) * stripes * rng.uniform(-1, 1, 3), 0, 1)


def _yaw(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def _camera(rng: np.random.Generator, near: bool = False) -> np.ndarray:
    """World-from-camera (4, 4), OpenCV axes, looking at the table centre from above.

    near: moving_synth's ranges (0.4-0.6 m, 50-85 deg elevation) instead of 0.5-0.8 m, 45-80 deg.
    """
    dist = rng.uniform(0.4, 0.6) if near else rng.uniform(0.5, 0.8)
    elev = np.deg2rad(rng.uniform(50, 85) if near else rng.uniform(45, 80))
    azim = rng.uniform(0, 2 * np.pi)
    eye = dist * np.array([np.cos(elev) * np.cos(azim), np.cos(elev) * np.sin(azim), np.sin(elev)])
    z = -eye + rng.normal(scale=0.03, size=3)
    z /= np.linalg.norm(z)
    x = np.cross(z, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, z], 1)
    T[:3, 3] = eye
    return T


class WindowGenerator:
    """Makes training windows: ``window(rng) -> list[SynthFrame]`` of length L.

    library=False: trimesh primitives with striped textures, grasps from the
    built-in sampler (``_grasps``). library=True: the object library's ``train``
    set (never used by a benchmark split), moving_synth's camera ranges and image
    geometry, and grasps from the ``antipodal`` detector run on the observed
    cloud (what the tracker meets at test time); each grasp's object is the one
    of the observed point nearest to its centre (0 = table: no label).
    """

    def __init__(self, length: int = 4, grasps: int = 256, library: bool = False, detector_grasps: int = 1024) -> None:
        self.length, self.grasps, self.library = length, grasps, library
        self._objects = None
        self._detector = None
        self.detector_grasps = detector_grasps

    def _library_objects(self):
        if self._objects is None:
            from tracking_zoo.objects.library import load_object_set

            objs = load_object_set("train")
            self._objects = [(o.mesh, np.asarray(o.vertex_colors)[np.asarray(o.mesh.faces)].mean(1)) for o in objs]
        return self._objects

    def window(self, rng: np.random.Generator) -> list[SynthFrame]:
        """L frames of one random scene with random rigid motion between them."""
        n = int(rng.integers(2, 6))
        if self.library:
            lib = self._library_objects()
            pick = rng.choice(len(lib), n, replace=n > len(lib))
            meshes = [lib[i][0] for i in pick]
            colours = [lib[i][1] for i in pick]
        else:
            meshes = [_random_mesh(rng) for _ in range(n)]
            colours = [_face_colours(m, rng) for m in meshes]
        if rng.random() < 0.3:  # identical objects side by side: what the global feature is for
            k = int(rng.integers(1, n)) if n > 1 else 0
            meshes[k], colours[k] = meshes[0].copy(), colours[0]
        # start poses (world-from-object) spread on the table, then a motion per object
        starts, motions = [], []
        rigid = rng.random() < 0.3
        common = (rng.uniform(-0.2, 0.2, 2), rng.uniform(-2.0, 2.0))
        for _ in range(n):
            T = np.eye(4)
            T[:3, :3] = _yaw(rng.uniform(0, 2 * np.pi))
            T[:2, 3] = rng.uniform(-0.12, 0.12, 2) if self.library else rng.uniform(-0.15, 0.15, 2)
            starts.append(T)
            motions.append(common if rigid else (rng.uniform(-0.2, 0.2, 2), rng.uniform(-2.0, 2.0)))
        cam = _camera(rng, near=self.library)
        times = np.concatenate([[0.0], np.sort(rng.uniform(0.05, 1.0, self.length - 2)), [1.0]])
        times *= rng.uniform(0.1, 1.0)
        frames = []
        for tau in times:
            poses = []
            for T0, (v, w) in zip(starts, motions):
                T = T0.copy()
                T[:3, :3] = _yaw(w * tau) @ T0[:3, :3]
                T[:2, 3] = T0[:2, 3] + v * tau
                poses.append(T)
            frames.append(self._render(meshes, colours, poses, cam, rng))
        return frames

    def _render(self, meshes, colours, poses, cam, rng) -> SynthFrame:
        import open3d as o3d

        scene = o3d.t.geometry.RaycastingScene()
        tri_colours = []
        for m, c, T in zip(meshes, colours, poses):
            v = m.vertices @ T[:3, :3].T + T[:3, 3]
            scene.add_triangles(o3d.core.Tensor(v.astype(np.float32)), o3d.core.Tensor(m.faces.astype(np.uint32)))
            tri_colours.append(c)
        table = np.array([[-0.6, -0.6, 0], [0.6, -0.6, 0], [0.6, 0.6, 0], [-0.6, 0.6, 0]], np.float32)
        scene.add_triangles(o3d.core.Tensor(table), o3d.core.Tensor(np.array([[0, 1, 2], [0, 2, 3]], np.uint32)))
        W, H, fl = (LIB_W, LIB_H, LIB_FOCAL) if self.library else (IMAGE_W, IMAGE_H, FOCAL)
        u, v = np.meshgrid(np.arange(W) + 0.5, np.arange(H) + 0.5)
        d_cam = np.stack([(u - W / 2) / fl, (v - H / 2) / fl, np.ones_like(u)], -1).reshape(-1, 3)
        d_w = d_cam @ cam[:3, :3].T
        d_w /= np.linalg.norm(d_w, axis=1, keepdims=True)
        rays = np.concatenate([np.broadcast_to(cam[:3, 3], d_w.shape), d_w], 1).astype(np.float32)
        hit = scene.cast_rays(o3d.core.Tensor(rays))
        th = hit["t_hit"].numpy()
        ok = np.isfinite(th) & (th < 2.0)
        gid = hit["geometry_ids"].numpy()[ok].astype(np.int64)
        pid = hit["primitive_ids"].numpy()[ok].astype(np.int64)
        nrm = hit["primitive_normals"].numpy()[ok]
        p_w = cam[:3, 3] + d_w[ok] * th[ok, None]
        p_w += rng.normal(scale=0.001, size=p_w.shape)
        n_obj = len(meshes)
        cols = np.empty((len(gid), 3))
        for g in range(n_obj):
            sel = gid == g
            cols[sel] = tri_colours[g][pid[sel]]
        tab = gid == n_obj
        checker = ((np.floor(p_w[tab, 0] / 0.05) + np.floor(p_w[tab, 1] / 0.05)) % 2)[:, None]
        cols[tab] = 0.45 + 0.1 * checker
        cols = np.clip(cols + rng.normal(scale=0.02, size=cols.shape), 0, 1)
        inv = np.linalg.inv(cam)
        pts_c = p_w @ inv[:3, :3].T + inv[:3, 3]
        obj_poses = {g + 1: inv @ T for g, T in enumerate(poses)}
        if self.library:
            R_c, t_c, obj = self._detect(pts_c, cols, gid, n_obj, cam, rng)
        else:
            R_grasp, t_grasp, obj = self._grasps(scene, p_w, nrm, gid, n_obj, cam, rng)
            R_c = np.einsum("ij,njk->nik", inv[:3, :3], R_grasp)
            t_c = t_grasp @ inv[:3, :3].T + inv[:3, 3]
        return SynthFrame(pts_c.astype(np.float32), cols.astype(np.float32), R_c, t_c, obj, obj_poses, cam)

    def _detect(self, pts_c, cols, gid, n_obj, cam, rng):
        """The antipodal detector's grasps (camera frame) on a 20000-point cloud; object ids 1..n."""
        from scipy.spatial import cKDTree

        from tracking_zoo.frames import Frame

        if self._detector is None:
            from omegaconf import OmegaConf

            from tracking_zoo.config import build

            self._detector = build("detector", OmegaConf.create({"name": "antipodal", "num_grasps": self.detector_grasps}))
        keep = rng.choice(len(pts_c), min(20000, len(pts_c)), replace=False)
        K = np.array([[LIB_FOCAL, 0, LIB_W / 2], [0, LIB_FOCAL, LIB_H / 2], [0, 0, 1.0]])
        frame = Frame(pts_c[keep], cols[keep], 0.0, K, cam, (LIB_W, LIB_H), 0)
        g = self._detector.detect(frame).grasps
        if len(g) == 0:
            raise RuntimeError("the detector found no grasp")
        sel = rng.choice(len(g), self.grasps, replace=len(g) < self.grasps)
        g = g[sel]
        _, near = cKDTree(pts_c[keep]).query(g.translations)
        ids = gid[keep][near]
        obj = np.where(ids < n_obj, ids + 1, 0)
        return g.rotation_matrices.copy(), g.translations.copy(), obj

    def _grasps(self, scene, p_w, nrm, gid, n_obj, cam, rng):
        """Antipodal-style grasps on the visible object points (world frame); object ids 1..n."""
        import open3d as o3d

        on_obj = np.nonzero(gid < n_obj)[0]
        M = self.grasps
        if len(on_obj) == 0:
            raise RuntimeError("no object visible")
        cand = rng.choice(on_obj, size=3 * M, replace=True)
        p, n = p_w[cand], nrm[cand]
        n = n * np.where((n * (p - cam[:3, 3])).sum(1) > 0, -1.0, 1.0)[:, None]  # outward = towards the camera
        rays = np.concatenate([p - 0.002 * n, -n], 1).astype(np.float32)
        hit = scene.cast_rays(o3d.core.Tensor(rays))
        w = hit["t_hit"].numpy() + 0.002
        same = hit["geometry_ids"].numpy().astype(np.int64) == gid[cand]
        ok = np.isfinite(w) & same & (w < 0.095) & (w > 0.005)
        y = n
        view = p - cam[:3, 3]
        a = view - (view * y).sum(1, keepdims=True) * y
        a /= np.linalg.norm(a, axis=1, keepdims=True) + 1e-9
        ang = rng.uniform(-0.7, 0.7, len(a))  # turn the approach about the closing axis
        z = np.cross(a, y)
        a = np.cos(ang)[:, None] * a + np.sin(ang)[:, None] * z
        z = np.cross(a, y)
        ok &= a[:, 2] < 0.2  # not from below
        ok &= np.linalg.norm(z, axis=1) > 0.5
        idx = np.nonzero(ok)[0]
        if len(idx) == 0:
            raise RuntimeError("no grasp found")
        idx = idx[:M] if len(idx) >= M else np.concatenate([idx, rng.choice(idx, M - len(idx))])
        R = np.stack([a[idx], y[idx], z[idx]], -1)
        U, _, Vt = np.linalg.svd(R)
        R = U @ Vt
        t = p[idx] - n[idx] * (w[idx, None] / 2)
        return R, t, gid[cand][idx] + 1
