"""Aligning each target's reference neighbourhood to the current cloud (``tracker.hybrid.align.dist``; not in the paper).

The correspondence-voted motion of the hybrid pipeline (``transfer.py``) gets the translation of a
target's neighbourhood right but hardly its rotation: the context grasps' centres
often lie near a line (measured on val with antipodal detections: a median spread
of 3 mm across it), and rotation about that line is unobservable from centres. Here
the points of the reference frame within ``radius`` of the target's reference
grasp (the table plane removed) are registered onto this frame's cloud by
ICP (open3d; point-to-point, then point-to-plane, or point-to-point again without
``point_to_plane``), starting at the motion the correspondences gave and accepting only correspondences within ``dist``. The source is always the
reference frame, so errors do not accumulate from frame to frame. All clouds are
in the reference camera's frame (the tracker's camera compensation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree

reg = o3d.pipelines.registration
CROP_MARGIN = 0.03  # m


@dataclass
class Alignment:
    """Motions T (F, 4, 4) from the reference frame to this one and their ICP fitness (F,)."""

    T: np.ndarray
    fitness: np.ndarray


def _cloud(points: np.ndarray, voxel: float, colors: np.ndarray | None = None) -> o3d.geometry.PointCloud:
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, dtype=np.float64)))
    if colors is not None:
        pcd.colors = o3d.utility.Vector3dVector(np.asarray(colors, dtype=np.float64))
    return pcd.voxel_down_sample(voxel) if voxel > 0 else pcd


def _refit_plane(pts: np.ndarray, model: np.ndarray, tol: float, rounds: int = 5) -> tuple[np.ndarray, float, float]:
    """The plane (n (3,), d, tol) fitted by least squares to the points pts (N, 3) within tol of it,
    starting at model (4,) and repeated until its inliers stay the same. open3d's RANSAC runs its
    draws on several threads, so even seeded its pick varies from run to run; the refit lands on
    the same plane from any of them."""
    n, d = model[:3] / np.linalg.norm(model[:3]), model[3] / np.linalg.norm(model[:3])
    inl = None
    for _ in range(rounds):
        now = np.abs(pts @ n + d) <= tol
        if inl is not None and np.array_equal(now, inl) or now.sum() < 3:
            break
        inl = now
        c = pts[inl].mean(0)
        n = np.linalg.svd(pts[inl] - c, full_matrices=False)[2][-1]
        d = -float(n @ c)
    return n, float(d), tol


class ReferenceAligner:
    """Reference neighbourhoods of K targets, registered onto later clouds.

    points (N, 3): the reference frame's cloud (m, reference camera frame); centres
    (K, 3): the targets' reference grasp centres; radius, voxel, dist, plane_dist in m.
    colors (N, 3) in [0, 1]: the reference frame's colours, for ``check`` with a colour tolerance
    (later clouds then need their colours too).
    """

    def __init__(self, points: np.ndarray, centres: np.ndarray, radius: float, voxel: float, dist: float,
                 plane_dist: float = 0.01, iterations: int = 30, point_to_point: bool = True,
                 point_to_plane: bool = True, colors: np.ndarray | None = None) -> None:
        self.radius, self.voxel, self.dist, self.iterations = radius, voxel, dist, iterations
        self.point_to_point, self.point_to_plane = point_to_point, point_to_plane
        self.use_colour = colors is not None
        pcd = _cloud(points, voxel, colors)
        self.plane = None
        if len(pcd.points) >= 50:
            # the dominant plane (the table) is static and would pin the alignment in place
            o3d.utility.random.seed(0)
            model, inl = pcd.segment_plane(distance_threshold=plane_dist, ransac_n=3, num_iterations=200)
            if len(inl) >= 0.2 * len(pcd.points):
                self.plane = _refit_plane(np.asarray(pcd.points), np.asarray(model, dtype=np.float64), plane_dist)
        all_pts = np.asarray(pcd.points)
        off = self._off_plane(all_pts)
        pts, cols = all_pts[off], np.asarray(pcd.colors)[off] if self.use_colour else None
        self.sources = []
        for c in np.asarray(centres, dtype=np.float64):
            near = np.linalg.norm(pts - c, axis=1) <= radius
            self.sources.append(_cloud(pts[near], 0.0, None if cols is None else cols[near]))

    def _off_plane(self, pts: np.ndarray) -> np.ndarray:
        """The mask (N,) of pts (N, 3) farther than plane_dist from the table plane (all when there is none)."""
        if self.plane is None or len(pts) == 0:
            return np.ones(len(pts), bool)
        n, d, tol = self.plane
        return np.abs(pts @ n + d) > tol

    def surroundings(self, points: np.ndarray) -> np.ndarray:
        """points (N, 3) as the neighbourhoods are kept: the table plane removed, voxelised: (P, 3)."""
        return np.asarray(self._surroundings_cloud(points, None).points)

    def _surroundings_cloud(self, points: np.ndarray, colors: np.ndarray | None) -> o3d.geometry.PointCloud:
        pts = np.asarray(points, dtype=np.float64)
        keep = self._off_plane(pts)
        return _cloud(pts[keep], self.voxel, None if colors is None else np.asarray(colors)[keep])

    def align(self, points: np.ndarray, targets: np.ndarray, init: np.ndarray, check_dist: float = 0.0) -> Alignment:
        """Register targets' neighbourhoods (indices (F,)) onto points (N, 3), starting at init (F, 4, 4).

        Returns the refined motions and their fitness (share of source points with a
        correspondence within ``dist``, or within ``check_dist`` m when it is > 0; 0 where a
        neighbourhood or the cloud is too small). A target index may repeat, one row per start.
        """
        T = np.array(init, dtype=np.float64, copy=True)
        fit = np.zeros(len(targets))
        if len(targets) == 0:
            return Alignment(T, fit)
        sources = [self.sources[k] for k in targets]
        tgt = self._target(points, sources, T)
        if tgt is None:
            return Alignment(T, fit)
        tgt.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=3 * max(self.voxel, 0.003), max_nn=30))
        crit = reg.ICPConvergenceCriteria(relative_fitness=1e-6, relative_rmse=1e-6, max_iteration=self.iterations)
        est, p2p = reg.TransformationEstimationPointToPlane(), reg.TransformationEstimationPointToPoint()
        for j, src in enumerate(sources):
            if len(src.points) < 10:
                continue
            start = T[j]
            if self.point_to_point:
                # point-to-plane alone diverges from starts 1-3 cm off (a near-planar patch leaves its
                # system ill-conditioned: measured on val, fitness 0.99 at the start, 70 cm off after);
                # point-to-point first gets the centre, point-to-plane then the rotation
                start = reg.registration_icp(src, tgt, self.dist, start, p2p, crit).transformation
            # without point_to_plane the second pass is point-to-point too: on the oracle's detections the
            # point-to-plane pass moves an alignment started at the truth out of the gate about half the
            # time (research/studies/public-detections.md, section 9)
            res = reg.registration_icp(src, tgt, self.dist, start, est if self.point_to_plane else p2p, crit)
            T[j], fit[j] = np.asarray(res.transformation), res.fitness
            if check_dist > 0:
                fit[j] = reg.evaluate_registration(src, tgt, check_dist, res.transformation).fitness
        return Alignment(T, fit)

    def check(self, points: np.ndarray, targets: np.ndarray, T: np.ndarray, dist: float,
              colors: np.ndarray | None = None, colour_tol: float = 0.0) -> np.ndarray:
        """The share (F,) of each target's neighbourhood (indices (F,)), placed by T (F, 4, 4), that lies
        within dist m of points (N, 3); with colour_tol > 0 (an aligner built with colours, colors (N, 3)
        the cloud's), of a point whose colour lies within colour_tol too (RGB distance: the geometry
        alone fits a pose slid along a partly seen surface as well as the truth). 0 where a
        neighbourhood or the cloud is too small. No ICP."""
        fit = np.zeros(len(targets))
        sources = [self.sources[k] for k in targets]
        if colour_tol > 0 and (not self.use_colour or colors is None):
            raise ValueError("a colour check needs an aligner built with colours and the cloud's colours")
        tgt = self._target(points, sources, T, colors if colour_tol > 0 else None) if len(targets) else None
        if tgt is None:
            return fit
        tree = cKDTree(np.asarray(tgt.points)) if colour_tol > 0 else None
        for j, src in enumerate(sources):
            if len(src.points) < 10:
                continue
            if tree is None:
                fit[j] = reg.evaluate_registration(src, tgt, dist, T[j]).fitness
                continue
            placed = np.asarray(src.points) @ T[j][:3, :3].T + T[j][:3, 3]
            d, i = tree.query(placed, k=1, distance_upper_bound=dist)
            ok = np.isfinite(d)
            dc = np.linalg.norm(np.asarray(tgt.colors)[i[ok]] - np.asarray(src.colors)[ok], axis=1)
            fit[j] = float((dc <= colour_tol).sum()) / len(placed)
        return fit

    def _target(self, points: np.ndarray, sources: list, T: np.ndarray,
                colors: np.ndarray | None = None) -> o3d.geometry.PointCloud | None:
        """points (N, 3) (colours (N, 3)) off the table, voxelised and cropped to near the sources placed by
        T (F, 4, 4) (CROP_MARGIN more for what a start got wrong); None when fewer than 10 points are left."""
        centres = np.stack([(T[j] @ np.append(src.get_center(), 1.0))[:3] if len(src.points) else T[j][:3, 3]
                            for j, src in enumerate(sources)])
        pcd = self._surroundings_cloud(points, colors)
        pts = np.asarray(pcd.points)
        near, _ = cKDTree(centres).query(pts, k=1, distance_upper_bound=self.radius + 2 * self.dist + CROP_MARGIN)
        tgt = pcd.select_by_index(np.nonzero(np.isfinite(near))[0].tolist())
        return tgt if len(tgt.points) >= 10 else None


__all__ = ["Alignment", "ReferenceAligner"]
