"""A small model-free top-down detector for the executor tests (no learned weights, no ground truth)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import tracking_zoo as tz
from tracking_zoo.geometry import invert_pose, make_pose, transform_points


class TopDownDetector(tz.Detector):
    """One vertical grasp per point cluster above the table, closing across the cluster's narrow side.

    Clusters come from open3d DBSCAN on the points more than 8 mm above the support (the world
    height, through ``frame.camera_pose``, that most points lie at: the table or the tray).
    """

    name = "topdown_test"

    @dataclass
    class Config:
        num_grasps: int = 16
        depth: float = 0.025
        num_angles: int = 12

    def detect(self, frame: tz.Frame) -> tz.Detections:
        import open3d as o3d

        T = np.asarray(frame.camera_pose)
        world = transform_points(T, frame.points)
        counts, edges = np.histogram(world[:, 2], bins=np.arange(world[:, 2].min(), world[:, 2].min() + 0.1, 0.002))
        support = float(edges[np.argmax(counts)] + 0.001)
        above = world[world[:, 2] > support + 0.008]
        if len(above) < 20:
            return tz.Detections(tz.GraspGroup.empty())
        pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(above))
        labels = np.asarray(pcd.cluster_dbscan(eps=0.012, min_points=15))
        poses, widths, scores = [], [], []
        for lab in range(labels.max() + 1):
            pts = above[labels == lab]
            if len(pts) < 30:
                continue
            top = float(np.percentile(pts[:, 2], 95))
            # The top surface only: side points seen obliquely would pull the centre towards the camera.
            cap = pts[pts[:, 2] > top - 0.01]
            centre = cap[:, :2].mean(axis=0)
            xy = cap[:, :2] - centre
            for ang in np.arange(self.cfg.num_angles) * np.pi / self.cfg.num_angles:
                c2 = np.array([np.cos(ang), np.sin(ang)])
                width = float(np.ptp(xy @ c2)) + 0.01
                if width > 0.1:
                    continue
                a = np.array([0.0, 0.0, -1.0])
                c = np.array([c2[0], c2[1], 0.0])
                R = np.stack([a, c, np.cross(a, c)], axis=1)
                t = np.array([*centre, top])
                poses.append(make_pose(R, t))
                widths.append(width)
                scores.append(1.0 - 5.0 * width)  # narrow grasps first
        if not poses:
            return tz.Detections(tz.GraspGroup.empty())
        cam = invert_pose(T) @ np.stack(poses)
        g = tz.GraspGroup.from_parts(cam[:, :3, :3], cam[:, :3, 3], scores=np.array(scores), widths=np.array(widths),
                                     depths=self.cfg.depth)
        return tz.Detections(g.sort_by_score()[: self.cfg.num_grasps])


class _Reported(tz.Tracker):
    """Follows its target to the nearest detection each frame and reports it with its pose changed by :meth:`report`."""

    def reset(self, frame: tz.Frame, detections: tz.Detections, targets: tz.GraspGroup) -> None:
        self.last = targets[0]

    def update(self, frame: tz.Frame, detections: tz.Detections) -> tz.GraspGroup:
        g = detections.grasps
        if len(g):
            i = int(np.argmin(np.linalg.norm(g.translations - self.last.translations[0], axis=1)))
            self.last = g[i].with_columns(track_ids=self.last.track_ids)
        return self.last.with_poses(self.report(self.last.poses[0].copy())[None])

    def report(self, pose: np.ndarray) -> np.ndarray:
        """The reported pose (4, 4) of the followed grasp's ``pose`` (4, 4, modifiable)."""
        raise NotImplementedError


class TiltingTracker(_Reported):
    """Reports its followed target tipped by ``tilt_deg`` about the closing axis: a grasp the arm
    cannot reach (the executor's tilt limit is 45 deg)."""

    name = "tilting_test"

    @dataclass
    class Config:
        tilt_deg: float = 70.0

    def report(self, pose: np.ndarray) -> np.ndarray:
        from scipy.spatial.transform import Rotation

        pose[:3, :3] = Rotation.from_rotvec(np.deg2rad(self.cfg.tilt_deg) * pose[:3, 1]).as_matrix() @ pose[:3, :3]
        return pose


class ShiftedTracker(_Reported):
    """Reports its followed target shifted by ``shift_m`` along its closing axis: a grasp whose open
    finger lands on the object's top."""

    name = "shifted_test"

    @dataclass
    class Config:
        shift_m: float = 0.035

    def report(self, pose: np.ndarray) -> np.ndarray:
        pose[:3, 3] += self.cfg.shift_m * pose[:3, 1]
        return pose


class RejectedOutputDetector(TopDownDetector):
    """The top-down detector, but every ``every``-th call after the first ``clean_calls`` builds its
    grasps from rotations scaled by 1.05 (far from orthonormal, beyond any round-off repair) or,
    on alternate rejections, with a NaN translation: the validation of the grasps rejects them."""

    name = "rejected_output_test"

    @dataclass
    class Config(TopDownDetector.Config):
        every: int = 3
        clean_calls: int = 2

    def __init__(self, cfg: Config) -> None:
        super().__init__(cfg)
        self.calls = 0

    def detect(self, frame: tz.Frame) -> tz.Detections:
        self.calls += 1
        det = super().detect(frame)
        n = self.calls - self.cfg.clean_calls
        if n <= 0 or n % self.cfg.every or not len(det.grasps):
            return det
        g = det.grasps
        R, t = g.rotation_matrices.copy(), g.translations.copy()
        if (n // self.cfg.every) % 2:
            R *= 1.05
        else:
            t[0, 0] = np.nan
        return tz.Detections(tz.GraspGroup.from_parts(R, t, scores=g.scores, widths=g.widths, depths=g.depths))
