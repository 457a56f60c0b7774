"""open3d implementation of the ``pose6d`` tracker (see :class:`tz_pose6d.Pose6DTracker`).

Poses are camera-from-object (4, 4); the object frame of a track is the
camera frame of frame 0, so a reference grasp G_k^0 moves to T^j G_k^0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import open3d as o3d

import tracking_zoo as tz
from tracking_zoo.geometry import invert_pose, rotation_angle, transform_points
from tracking_zoo.gripper import closing_region_mask
from tracking_zoo.threads import set_open3d_threads

reg = o3d.pipelines.registration
o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)  # RANSAC fallbacks are expected, not news


def _cloud(points: np.ndarray, colors: np.ndarray | None = None, normals: np.ndarray | None = None) -> o3d.geometry.PointCloud:
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, dtype=np.float64)))
    if colors is not None:
        pcd.colors = o3d.utility.Vector3dVector(np.asarray(colors, dtype=np.float64))
    if normals is not None:
        pcd.normals = o3d.utility.Vector3dVector(np.asarray(normals, dtype=np.float64))
    return pcd


def rigid_poses(T: np.ndarray) -> np.ndarray:
    """T (..., 4, 4) with its rotation projected back onto SO(3): composed registrations
    drift off orthonormality by ~1e-4 over a sequence, which GraspGroup refuses."""
    from scipy.spatial.transform import Rotation

    out = np.array(T, dtype=np.float64, copy=True)
    out[..., :3, :3] = Rotation.from_matrix(out[..., :3, :3].reshape(-1, 3, 3)).as_matrix().reshape(out[..., :3, :3].shape)
    out[..., 3, :] = (0.0, 0.0, 0.0, 1.0)
    return out


def _plane_in_camera(plane_world: np.ndarray, camera_pose: np.ndarray) -> np.ndarray:
    """A world plane (n, d) with n.p + d = 0 expressed in a camera frame (world-from-camera pose)."""
    n_w, d_w = plane_world[:3], plane_world[3]
    R, t = camera_pose[:3, :3], camera_pose[:3, 3]
    return np.concatenate([R.T @ n_w, [n_w @ t + d_w]])


@dataclass
class Scene:
    """One frame's table-free cloud, down-sampled, with normals towards the camera."""

    points: np.ndarray  # (N, 3)
    colors: np.ndarray  # (N, 3)
    normals: np.ndarray  # (N, 3)


@dataclass
class Track:
    """One tracked object: keyframe points in the object frame and its pose history."""

    targets: np.ndarray  # indices into the reference group
    kf_points: list[np.ndarray]
    kf_colors: list[np.ndarray]
    kf_normals: list[np.ndarray]
    kf_poses: list[np.ndarray]
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    prev_pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    lost: bool = False

    def model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.concatenate(self.kf_points), np.concatenate(self.kf_colors), np.concatenate(self.kf_normals)


class PoseTracking:
    """State of one sequence: the table plane, the tracks, the references."""

    def __init__(self, cfg, frame: tz.Frame, targets: tz.GraspGroup) -> None:
        self.cfg = cfg
        o3d.utility.random.seed(int(cfg.seed))
        set_open3d_threads(cfg.threads)
        self.targets = targets
        pts = np.asarray(frame.points, dtype=np.float64)
        plane = self._fit_plane(pts)
        # The table plane in world coordinates (n_w = R n_c, d_w = d_c - n_w . t), so that
        # later frames get it through their camera poses, even when the camera moves.
        R, t = frame.camera_pose[:3, :3], frame.camera_pose[:3, 3]
        n_w = R @ plane[:3]
        self.plane_world = np.concatenate([n_w, [plane[3] - n_w @ t]])
        scene = self._scene(frame)
        self.tracks = self._segment(scene, targets)

    # -- frame preprocessing -----------------------------------------------------------
    def _fit_plane(self, pts: np.ndarray) -> np.ndarray:
        """The dominant plane (n, d) of the cloud, n towards the camera (the origin)."""
        pcd = _cloud(pts).voxel_down_sample(self.cfg.voxel)
        model, _ = pcd.segment_plane(distance_threshold=self.cfg.plane_dist, ransac_n=3, num_iterations=500)
        plane = np.asarray(model, dtype=np.float64)
        plane /= np.linalg.norm(plane[:3])
        if plane[3] < 0:  # signed distance of the camera centre (origin) must be positive
            plane = -plane
        return plane

    def _scene(self, frame: tz.Frame) -> Scene:
        plane = _plane_in_camera(self.plane_world, frame.camera_pose)
        pts = np.asarray(frame.points, dtype=np.float64)
        above = pts @ plane[:3] + plane[3] > self.cfg.plane_dist
        pcd = _cloud(pts[above], frame.colors[above]).voxel_down_sample(self.cfg.voxel)
        if len(pcd.points) >= 3:
            pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=3 * self.cfg.voxel, max_nn=30))
            pcd.orient_normals_towards_camera_location(np.zeros(3))
        p = np.asarray(pcd.points)
        n = np.asarray(pcd.normals) if pcd.has_normals() else np.zeros_like(p)
        return Scene(p, np.asarray(pcd.colors), n)

    def _segment(self, scene: Scene, targets: tz.GraspGroup) -> list[Track]:
        cfg = self.cfg
        labels = np.asarray(_cloud(scene.points).cluster_dbscan(eps=cfg.cluster_eps, min_points=cfg.cluster_min_points))
        inside = closing_region_mask(scene.points, targets) if len(scene.points) else np.zeros((len(targets), 0), bool)
        label_of = np.full(len(targets), -1)
        for k in range(len(targets)):
            lab = labels[inside[k] & (labels >= 0)] if len(labels) else np.zeros(0, int)
            if lab.size:
                label_of[k] = np.bincount(lab).argmax()
            elif len(labels) and (labels >= 0).any():
                valid = np.nonzero(labels >= 0)[0]
                d = np.linalg.norm(scene.points[valid] - targets.translations[k], axis=1)
                label_of[k] = labels[valid[np.argmin(d)]]
        tracks = []
        for lab in np.unique(label_of):
            ks = np.nonzero(label_of == lab)[0]
            if lab < 0:  # nothing to track for these targets: they stay lost
                tracks.append(Track(ks, [], [], [], [], lost=True))
                continue
            m = labels == lab
            tracks.append(Track(ks, [scene.points[m]], [scene.colors[m]], [scene.normals[m]], [np.eye(4)]))
        return tracks

    # -- registration ---------------------------------------------------------------------
    def _icp(self, src: o3d.geometry.PointCloud, tgt: o3d.geometry.PointCloud, init: np.ndarray, coarse: bool = False):
        """ICP at ``icp_dist``; with ``coarse``, first a pass at 3x that distance (for objects
        that moved further than ``icp_dist`` from the prediction)."""
        cfg = self.cfg
        T = init
        passes = ((3 * cfg.icp_dist, 20), (cfg.icp_dist, 30)) if coarse else ((cfg.icp_dist, 40),)
        for dist, iters in passes:
            crit = reg.ICPConvergenceCriteria(relative_fitness=1e-6, relative_rmse=1e-6, max_iteration=iters)
            if cfg.icp == "colored":
                res = reg.registration_colored_icp(src, tgt, dist, T, reg.TransformationEstimationForColoredICP(), crit)
            else:
                if cfg.icp == "point_to_point_then_plane":
                    T = reg.registration_icp(src, tgt, dist, T, reg.TransformationEstimationPointToPoint(), crit).transformation
                res = reg.registration_icp(src, tgt, dist, T, reg.TransformationEstimationPointToPlane(), crit)
            T = res.transformation
        return res

    def _global(self, src: o3d.geometry.PointCloud, tgt: o3d.geometry.PointCloud) -> np.ndarray:
        v = self.cfg.voxel
        param = o3d.geometry.KDTreeSearchParamHybrid(radius=5 * v, max_nn=100)
        f_src = reg.compute_fpfh_feature(src, param)
        f_tgt = reg.compute_fpfh_feature(tgt, param)
        res = reg.registration_ransac_based_on_feature_matching(
            src, tgt, f_src, f_tgt, True, 1.5 * v, reg.TransformationEstimationPointToPoint(False), 3,
            [reg.CorrespondenceCheckerBasedOnEdgeLength(0.9), reg.CorrespondenceCheckerBasedOnDistance(1.5 * v)],
            reg.RANSACConvergenceCriteria(20000, 0.999),
        )
        return np.asarray(res.transformation)

    def _register(self, tr: Track, scene: Scene) -> tuple[np.ndarray, float]:
        """Best pose (camera-from-object) of a track in this frame and its fitness."""
        cfg = self.cfg
        pts, cols, nrm = tr.model()
        velocity = tr.pose @ invert_pose(tr.prev_pose)
        pred = velocity @ tr.pose
        # Only model points facing the camera at the prediction can be seen now.
        p_cam = transform_points(pred, pts)
        facing = np.einsum("ij,ij->i", nrm @ pred[:3, :3].T, -p_cam) > 0
        if facing.sum() < 10:
            facing[:] = True
        src = _cloud(pts[facing], cols[facing], nrm[facing])
        center = transform_points(pred, pts.mean(axis=0, keepdims=True))[0]
        radius = np.linalg.norm(pts - pts.mean(axis=0), axis=1).max()

        def crop(r: float) -> o3d.geometry.PointCloud:
            idx = np.nonzero(np.linalg.norm(scene.points - center, axis=1) < r)[0]
            return _cloud(scene.points[idx], scene.colors[idx], scene.normals[idx])

        tgt = crop(radius + cfg.crop_margin)
        # Candidates, cheapest first; the next is tried only while none fits well.
        cands: list[tuple[np.ndarray, float]] = []
        if len(tgt.points) >= 10:
            for coarse in (False, True) if cfg.coarse_icp else (False,):
                res = self._icp(src, tgt, pred, coarse)
                cands.append((np.asarray(res.transformation), res.fitness))
                if res.fitness >= cfg.min_fitness:
                    break
        if not cands or max(f for _, f in cands) < cfg.min_fitness:
            wide = crop(radius + 2 * cfg.crop_margin + np.linalg.norm(velocity[:3, 3]))
            if len(wide.points) >= 10:
                res = self._icp(src, wide, self._global(src, wide))
                cands.append((np.asarray(res.transformation), res.fitness))
        if not cands:
            return tr.pose, 0.0
        # Among fits about as good as the best (symmetric shapes fit several poses equally),
        # take the one closest to the prediction.
        best = max(f for _, f in cands)
        near = [(T, f) for T, f in cands if f >= best - cfg.fitness_tie]
        T, f = min(near, key=lambda c: rotation_angle(c[0][:3, :3] @ pred[:3, :3].T) + np.linalg.norm(c[0][:3, 3] - pred[:3, 3]) / 0.03)
        return T, float(f)

    def _maybe_add_keyframe(self, tr: Track, scene: Scene, T: np.ndarray) -> None:
        cfg = self.cfg
        angles = [np.degrees(rotation_angle(T[:3, :3] @ K[:3, :3].T)) for K in tr.kf_poses]
        if min(angles) < cfg.keyframe_angle_deg:
            return
        pts, _, _ = tr.model()
        if len(scene.points) == 0:
            return
        from scipy.spatial import cKDTree

        dist, _ = cKDTree(transform_points(T, pts)).query(scene.points, k=1)
        near = dist <= cfg.icp_dist
        center = transform_points(T, pts.mean(axis=0, keepdims=True))[0]
        radius = np.linalg.norm(pts - pts.mean(axis=0), axis=1).max()
        near &= np.linalg.norm(scene.points - center, axis=1) < radius + cfg.icp_dist
        if near.sum() < 10:
            return
        T_inv = invert_pose(T)
        tr.kf_points.append(transform_points(T_inv, scene.points[near]))
        tr.kf_colors.append(scene.colors[near])
        tr.kf_normals.append(scene.normals[near] @ T_inv[:3, :3].T)
        tr.kf_poses.append(T.copy())
        if len(tr.kf_poses) > cfg.keyframes:  # keep the first (the reference view), drop the oldest other
            for lst in (tr.kf_points, tr.kf_colors, tr.kf_normals, tr.kf_poses):
                del lst[1]

    # -- per frame ------------------------------------------------------------------------
    def update(self, frame: tz.Frame) -> tz.GraspGroup:
        scene = self._scene(frame)
        poses, rows = [], []
        for tr in self.tracks:
            if not tr.kf_points:
                continue
            T, fit = self._register(tr, scene)
            if fit < self.cfg.lost_fitness:
                tr.lost = True
                tr.prev_pose = tr.pose  # no velocity while lost
                continue
            tr.lost = False
            T = rigid_poses(T)
            tr.prev_pose, tr.pose = tr.pose, T
            if fit >= self.cfg.min_fitness:
                self._maybe_add_keyframe(tr, scene, T)
            for k in tr.targets:
                poses.append(T @ self.targets.poses[k])
                rows.append(k)
        if not rows:
            return tz.GraspGroup.empty()
        order = np.argsort(rows)
        return self.targets[np.asarray(rows)[order]].with_poses(rigid_poses(np.asarray(poses)[order]))
