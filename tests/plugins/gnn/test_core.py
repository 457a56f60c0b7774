import numpy as np
from scipy.spatial.transform import Rotation

from tracking_zoo.geometry import make_pose
from tracking_zoo.grasps import GraspGroup
from tz_gnn.core import anchor_indices


def test_a_targets_anchor_is_the_nearest_detection_in_position_and_rotation():
    """A detection at the target's very position but turned 90 deg about the approach loses to one 5 mm
    off with the target's rotation (the detector's many grasps about one contact point)."""
    R = Rotation.from_euler("xyz", [0.3, -0.2, 1.0]).as_matrix()
    target = GraspGroup.from_parts(R[None], np.array([[0.1, 0.0, 0.5]]))
    turned = R @ Rotation.from_euler("x", 90, degrees=True).as_matrix()
    dets = GraspGroup.from_parts(np.stack([turned, R, R]), np.array([[0.1, 0.0, 0.5], [0.1, 0.005, 0.5], [0.3, 0.0, 0.5]]))
    assert anchor_indices(target, dets).tolist() == [1]
    # the gripper's flip (180 deg about the approach) is the same grasp: it still wins over the turned one
    flipped = GraspGroup.from_parts(np.stack([turned, R @ np.diag([1.0, -1.0, -1.0])]), np.array([[0.1, 0.0, 0.5]] * 2))
    assert anchor_indices(target, flipped).tolist() == [1]
    assert np.allclose(make_pose(R, target.translations[0]), target.poses[0])
