"""The ``pose6d`` tracker: model-free 6D pose tracking of the target's object (BundleTrack-like)."""

from __future__ import annotations

from dataclasses import dataclass

import tracking_zoo as tz


class Pose6DTracker(tz.Tracker):
    """Track each target's object as a rigid body and move the reference grasp with it.

    In the spirit of BundleTrack (no CAD model, no learned segmentation).

    Inputs
        The frame's points, colours and camera pose; detections are ignored.
    Frame 0
        The table is removed with a RANSAC plane (its plane is carried to later
        frames through the camera poses), the rest is clustered (DBSCAN); each
        target takes the cluster under its closing region (else the cluster
        nearest its centre). Targets on one cluster share one track. The
        cluster's points, in the frame-0 camera frame, are the first keyframe.
    State kept per object
        A pool of keyframes (object points with normals and colours from the
        views where registration was good), the last two poses (constant
        velocity prediction).
    Per frame
        Crop the table-free cloud around the predicted object; register the
        keyframe points that face the camera to it with point-to-plane (or
        coloured, or point-to-point then point-to-plane) ICP from the
        prediction; when ICP fitness is low, re-initialise (optionally
        coarse-to-fine first) with FPFH + RANSAC on a wider crop refined by
        ICP; of the fits about as good as the best, the one nearest the
        prediction is kept (symmetric shapes fit several poses equally well).
        Output: T_obj^j G_k^0 for the object's targets. A new keyframe is added
        when the pose has turned by ``keyframe_angle_deg`` from every keyframe.
    Failure modes
        Lost (no output) while the best fitness is below ``lost_fitness``; the
        pose is kept and re-acquisition is tried each frame. Touching objects
        merge into one cluster; symmetric objects may slip about their axis;
        fast motion beyond the crop needs the global re-initialisation.
    Cost per frame
        One voxel down-sampling and normal estimation of the cloud, one ICP per
        tracked object (a few ms each), FPFH + RANSAC (tens of ms) when re-initialising.

    Thresholds (``min_fitness``, ``lost_fitness``) are chosen on the ``val`` split.
    """

    name = "pose6d"
    summary_keys = ()

    @dataclass
    class Config:
        voxel: float = 0.005  # m, down-sampling of clouds for registration
        plane_dist: float = 0.01  # m, RANSAC inlier distance of the table plane
        cluster_eps: float = 0.015  # m, DBSCAN neighbourhood
        cluster_min_points: int = 8
        crop_margin: float = 0.04  # m beyond the object's radius around the prediction
        icp_dist: float = 0.015  # m, ICP correspondence distance
        icp: str = "point_to_plane"  # or "colored", or "point_to_point_then_plane" (a point-to-point pass first)
        min_fitness: float = 0.6  # below: re-initialise with FPFH + RANSAC
        lost_fitness: float = 0.35  # below (after re-initialising): lost in this frame
        coarse_icp: bool = False  # when the fine ICP fails, try coarse-to-fine before RANSAC
        fitness_tie: float = 0.05  # fits within this of the best count as equal: the one nearest the prediction wins
        keyframes: int = 8
        keyframe_angle_deg: float = 15.0
        seed: int = 0
        # open3d's threads (process-wide; 0 = its default). Its ICP sums over threads in no fixed
        # order, so only one thread makes a run bit-reproducible (two runs of val: 0.538 vs 0.542)
        threads: int = 1

    def __init__(self, cfg: Config) -> None:
        super().__init__(cfg)
        if cfg.icp not in ("point_to_plane", "colored", "point_to_point_then_plane"):
            from tracking_zoo.errors import ConfigError

            raise ConfigError(f"tracker.icp must be 'point_to_plane', 'colored' or 'point_to_point_then_plane', got '{cfg.icp}'")
        self._impl = None

    def reset(self, frame: tz.Frame, detections: tz.Detections, targets: tz.GraspGroup) -> None:
        """Segment the targets' objects in ``frame`` and start their tracks."""
        from .tracker import PoseTracking

        self._impl = PoseTracking(self.cfg, frame, targets)

    def update(self, frame: tz.Frame, detections: tz.Detections) -> tz.GraspGroup:
        """Register every tracked object to ``frame``; the targets of objects found."""
        return self._impl.update(frame)


@tz.hookimpl
def register_trackers(register):
    register(Pose6DTracker)
