"""The project's frame and unit conventions, in one place.

Units
    Metres and radians everywhere inside the library. Centimetres and degrees
    appear only in reports (``summary.json`` keys ending in ``_cm`` / ``_deg``,
    tables, logs).

World frame
    z up; the table top is the plane z = 0.

Camera frame
    OpenCV: x right, y down, z forward (along the optical axis). ``Frame.points``
    are in the camera frame of that frame; ``Frame.camera_pose`` is the 4x4
    world-from-camera transform.

Grasp frame (graspnet's, bit-compatible with graspnetAPI)
    A grasp is (R, t) with R a 3x3 rotation whose columns are
      * x = R[:, 0]: the approach direction (from the gripper towards the object),
      * y = R[:, 1]: the closing direction (the fingers sit at +-width/2 along y),
      * z = R[:, 2] = x cross y: the gripper's height direction.
    t is the grasp centre: the midpoint between the finger pads at the start of
    the closing stroke. The finger tips reach ``depth`` beyond t along x; the
    gripper base lies behind t, at x = depth - FINGER_LENGTH.
    A parallel-jaw grasp turned by pi about its approach axis is the same grasp:
    R and R @ GRIPPER_FLIP are equivalent (see :mod:`tracking_zoo.geometry`).
"""

from __future__ import annotations

import numpy as np

#: Right-multiplying a grasp rotation by this gives the same physical grasp.
GRIPPER_FLIP: np.ndarray = np.diag([1.0, -1.0, -1.0])

#: Gripper model (graspnet's collision detector).
FINGER_WIDTH = 0.01  # m, finger thickness along the closing axis
FINGER_LENGTH = 0.06  # m, along the approach axis
GRIPPER_HEIGHT = 0.02  # m, along the grasp z axis
MAX_GRASP_WIDTH = 0.10  # m

#: The Franka Panda hand as Contact-GraspNet models it (cgn-pytorch's control points), along the
#: approach from the hand's base: the finger pads' centre line, where its contact points lie, and
#: the finger tips (m); and its largest opening (m). Its grasps map to the graspnet layout with
#: t on the pads' centre line, depth = PANDA_TIP_DEPTH - PANDA_CONTACT_DEPTH, and width = contact
#: distance + WIDTH_MARGIN (tracking_zoo.objects.contacts) capped at PANDA_MAX_WIDTH, which stays
#: below MAX_GRASP_WIDTH: every Panda grasp fits the graspnet gripper model.
PANDA_CONTACT_DEPTH = 0.1034
PANDA_TIP_DEPTH = 0.112204
PANDA_MAX_WIDTH = 0.08

#: "Same grasp" thresholds of the metrics and NMS (graspnet's).
SAME_GRASP_DIST = 0.03  # m
SAME_GRASP_ANGLE = np.deg2rad(30.0)  # rad

#: The published protocol's match thresholds (no flip, the angle clamped at 90 deg): see tracking_zoo.eval.published.
PUBLISHED_MATCH_DIST = 0.10  # m
PUBLISHED_MATCH_ANGLE = np.deg2rad(30.0)  # rad

#: Presence: a contact point is visible when within this of the first surface on its line of sight.
PRESENCE_TOL = 0.005  # m

#: Correspondence-label thresholds for training (the official code's).
CORR_LABEL_DIST = 0.03  # m
CORR_LABEL_ANGLE = np.deg2rad(45.0)  # rad

#: Friction coefficients of the force-closure score, best first.
FRICTION_COEFFS: tuple[float, ...] = (0.2, 0.4, 0.6, 0.8, 1.0, 1.2)

#: Length of one graspnet grasp row.
GRASP_ARRAY_LEN = 17
