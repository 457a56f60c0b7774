import numpy as np
from scipy.spatial.transform import Rotation

from tz_gnn.transfer import estimate_motion, mutual_matches


def _motion(deg, axis, shift):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.deg2rad(deg) * np.asarray(axis, float)).as_matrix()
    T[:3, 3] = shift
    return T


def _grid():
    """Nine grasp centres spanning 6 cm in two directions, 40 cm in front of the camera."""
    x, y = np.meshgrid([-0.03, 0.0, 0.03], [-0.03, 0.0, 0.03])
    return np.stack([x.ravel(), y.ravel(), np.full(9, 0.4)], 1)


def test_mutual_matches_keep_only_pairs_that_choose_each_other():
    S = np.array([[0.9, 0.1, 0.0], [0.8, 0.2, 0.1], [0.0, 0.1, 0.7]])
    rows, cols = mutual_matches(S)  # row 1's best (col 0) prefers row 0
    assert rows.tolist() == [0, 2] and cols.tolist() == [0, 2]
    assert mutual_matches(np.zeros((0, 4)))[0].size == 0


def test_kabsch_recovers_a_small_rigid_motion_and_ignores_an_outlier():
    src = _grid()
    T = _motion(6.0, [0, 0, 1], [0.01, -0.005, 0.002])
    dst = src @ T[:3, :3].T + T[:3, 3]
    dst[4] += [0.05, 0.0, 0.0]  # a wrong match
    m = estimate_motion(src, dst, inlier_dist=0.015)
    assert m.inliers == 8
    assert np.allclose(m.T, T, atol=1e-6)


def test_collinear_centres_leave_the_rotation_alone():
    src = np.stack([np.linspace(-0.03, 0.03, 5), np.zeros(5), np.full(5, 0.4)], 1)
    m = estimate_motion(src, src + [0.01, 0.0, 0.0], 0.015)
    assert np.allclose(m.T[:3, :3], np.eye(3)) and np.allclose(m.T[:3, 3], [0.01, 0.0, 0.0])
    assert estimate_motion(np.zeros((0, 3)), np.zeros((0, 3)), 0.015) is None
