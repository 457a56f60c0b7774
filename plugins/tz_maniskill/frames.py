"""The one place that converts between graspnet grasp axes and the Panda TCP frame.

graspnet (see :mod:`tracking_zoo.conventions`): R[:, 0] = approach, R[:, 1] = closing,
R[:, 2] = approach x closing; t = grasp centre, finger tips ``depth`` beyond t along the approach.
ManiSkill's Panda TCP (``panda_hand_tcp``, as ``Panda.build_grasp_pose`` builds it): columns
[closing x approach, closing, approach], i.e. z = approach, y = closing, x = -graspnet z.

Everything here is pure numpy on (4, 4) poses in one common frame (the world, in the executor).
"""

from __future__ import annotations

import numpy as np

from tracking_zoo.conventions import GRIPPER_FLIP
from tracking_zoo.geometry import make_pose, rotation_angle

#: Graspnet rotation -> TCP rotation: R_tcp = R_grasp @ GRASP_TO_TCP (columns [-z_g, y_g, x_g]).
GRASP_TO_TCP: np.ndarray = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])

#: How far the Panda TCP sits behind the finger tips along the approach (m). ManiSkill's TCP is
#: 0.1034 m from the hand flange; the pads' far end is about 1 cm beyond it.
TCP_BEHIND_TIPS = 0.01


def grasp_to_tcp(grasp_pose: np.ndarray, depth: float, reference_rotation: np.ndarray | None = None) -> np.ndarray:
    """TCP pose (4, 4) that executes a graspnet grasp (pose (4, 4), ``depth`` m).

    A grasp and its gripper flip (R @ diag(1, -1, -1)) are the same grasp; when
    ``reference_rotation`` (3, 3) is given the one whose TCP rotation is nearer to it is used,
    so the wrist does not turn by pi for nothing.
    """
    R = np.asarray(grasp_pose, dtype=np.float64)[:3, :3]
    t = np.asarray(grasp_pose, dtype=np.float64)[:3, 3]
    candidates = [R @ GRASP_TO_TCP, R @ GRIPPER_FLIP @ GRASP_TO_TCP]
    R_tcp = candidates[0]
    if reference_rotation is not None:
        angles = [float(rotation_angle(np.asarray(reference_rotation).T @ c)) for c in candidates]
        R_tcp = candidates[int(np.argmin(angles))]
    approach = R[:, 0]
    return make_pose(R_tcp, t + (depth - TCP_BEHIND_TIPS) * approach)


def tcp_to_grasp(tcp_pose: np.ndarray, depth: float) -> np.ndarray:
    """Inverse of :func:`grasp_to_tcp` (without the flip choice): graspnet grasp pose (4, 4)."""
    T = np.asarray(tcp_pose, dtype=np.float64)
    R = T[:3, :3] @ GRASP_TO_TCP.T
    return make_pose(R, T[:3, 3] - (depth - TCP_BEHIND_TIPS) * R[:, 0])


def retreat(tcp_pose: np.ndarray, distance: float) -> np.ndarray:
    """The pose ``distance`` m back along the TCP's approach (its z axis): the pre-grasp pose."""
    T = np.array(tcp_pose, dtype=np.float64, copy=True)
    T[:3, 3] -= distance * T[:3, 2]
    return T


def approach_axis(tcp_pose: np.ndarray) -> np.ndarray:
    """(3,) approach direction of a TCP pose (its z column)."""
    return np.asarray(tcp_pose, dtype=np.float64)[:3, 2]


def pose_errors(current: np.ndarray, target: np.ndarray) -> tuple[float, float, float]:
    """(XY distance m, 3D distance m, rotation angle rad) between two TCP poses (4, 4).

    The rotation ignores the gripper flip about the approach axis: a parallel-jaw gripper
    turned by pi closes on the same contacts.
    """
    d = np.asarray(target)[:3, 3] - np.asarray(current)[:3, 3]
    M = np.asarray(current)[:3, :3].T @ np.asarray(target)[:3, :3]
    flip = np.diag([-1.0, -1.0, 1.0])  # pi about the TCP z axis
    rot = min(float(rotation_angle(M)), float(rotation_angle(M @ flip)))
    return float(np.linalg.norm(d[:2])), float(np.linalg.norm(d)), rot


def sapien_pose_to_matrix(p: np.ndarray, q_wxyz: np.ndarray) -> np.ndarray:
    """Position (3,) and quaternion (4,) in SAPIEN's w, x, y, z order -> pose (4, 4)."""
    from scipy.spatial.transform import Rotation

    q = np.asarray(q_wxyz, dtype=np.float64)
    return make_pose(Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix(), np.asarray(p, dtype=np.float64))


def matrix_to_pd_ee_action(pose_in_base: np.ndarray, gripper: float) -> np.ndarray:
    """TCP pose (4, 4) in the robot-base frame -> a ``pd_ee_pose`` action (7,) float32.

    The controller reads [x, y, z, euler XYZ (intrinsic, as pytorch3d's ``euler_angles_to_matrix``
    and scipy's "XYZ"), gripper] with gripper -1 closed and 1 open.
    """
    from scipy.spatial.transform import Rotation

    T = np.asarray(pose_in_base, dtype=np.float64)
    euler = Rotation.from_matrix(T[:3, :3]).as_euler("XYZ")
    return np.concatenate([T[:3, 3], euler, [gripper]]).astype(np.float32)
