"""The ``antipodal`` detector: model-free grasps from one partial point cloud, no training.

Pipeline per frame (heavy code in :mod:`tz_antipodal.detector`, imported on first use):

1. find the dominant plane as the table (RANSAC) and keep the points above it; voxel-downsample
   them and estimate normals (open3d), oriented towards the camera;
2. pair seeds with every observed point whose normal faces the other way along the line joining
   them: antipodal pairs within the gripper width, mu <= max_mu, the most antipodal partners per seed.
   With ``side_normals`` the test is also made with the normals' line-of-sight parts removed: a
   camera above a lying cylinder sees only its top, whose normals lean towards the camera and fail
   the plain test, while the unseen contacts at its widest section face sideways;
3. close along the bisector of the pair's two inward normals (a partial view's normals lean towards
   the camera on both sides alike; the bisector cancels that); on a round section (both contacts
   about equally far from where the two normal lines meet) move the closing line to that centre and
   open to its diameter, since the seen contacts lie in front of the widest section; approach from
   the camera's side and at a few tilts about the closing axis;
4. reject grasps whose gripper body (fingers, base, approach column) contains observed points or
   crosses the table plane, checking every seed's best candidate before any seed's second (so
   that a few very antipodal regions cannot take all M places);
5. score = (1.1 - mu of the pair, graspnet's label convention) x a support factor (observed points
   between the fingers, saturating at 10); return the best M.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import tracking_zoo as tz


class AntipodalDetector(tz.Detector):
    """Analytic antipodal grasp detector (see the module docstring).

    Returns exactly ``num_grasps`` grasps sorted by score, fewer only when fewer valid grasps
    exist (possibly none: an empty group). Raises :class:`tracking_zoo.errors.InputError` on an
    empty cloud.
    """

    name = "antipodal"

    @dataclass
    class Config:
        #: M: grasps returned per frame
        num_grasps: int = 1024
        #: voxel size of the working cloud (m)
        voxel_size: float = 0.005
        #: radius of the normal estimation neighbourhood (m)
        normal_radius: float = 0.015
        #: seeds sampled per frame (off the table plane)
        num_seeds: int = 1500
        #: pairs are kept up to this friction coefficient
        max_mu: float = 1.2
        #: finger depth beyond the grasp centre (m)
        depth: float = 0.02
        #: approach tilts about the closing axis, deg (0 = from the camera's side)
        tilts_deg: list[float] = field(default_factory=lambda: [0.0, -30.0, 30.0])
        #: drop the dominant plane (the table) from the seeds when it holds this share of points
        table_min_share: float = 0.2
        #: also test pairs with their normals turned side-on (line-of-sight part removed), which
        #: finds round sections whose widest part the camera does not see
        side_normals: bool = True
        #: random seed for seed sampling (frames are processed deterministically)
        seed: int = 0
        #: open3d's threads (process-wide; 0 = its default): its seeded table RANSAC gives the
        #: same plane from run to run only on one thread (tracking_zoo.threads)
        threads: int = 1

    def __init__(self, cfg: Config) -> None:
        super().__init__(cfg)
        from .detector import check_config

        check_config(cfg)

    def detect(self, frame: tz.Frame) -> tz.Detections:
        """Grasps for one frame (camera frame), best first."""
        from .detector import detect_points

        return tz.Detections(detect_points(frame.points, self.cfg))

    def detect_points(self, points) -> tz.GraspGroup:
        """Grasps for a raw (N, 3) camera-frame cloud; InputError when it is empty or malformed."""
        from .detector import detect_points

        return detect_points(points, self.cfg)


@tz.hookimpl
def register_detectors(register):
    register(AntipodalDetector)
