import numpy as np
from scipy.spatial.transform import Rotation

from tracking_zoo.conventions import GRIPPER_FLIP
from tracking_zoo.geometry import grasp_distance, invert_pose, make_pose, nms_indices, pairwise_grasp_distance


def test_rotation_distance_against_scipy_with_flip():
    R1 = Rotation.random(200, random_state=1).as_matrix()
    R2 = Rotation.random(200, random_state=2).as_matrix()
    rel = Rotation.from_matrix(np.einsum("nji,njk->nik", R1, R2))
    rel_flip = Rotation.from_matrix(np.einsum("nji,njk->nik", R1, R2 @ GRIPPER_FLIP))
    expected = np.minimum(rel.magnitude(), rel_flip.magnitude())
    _, dR = grasp_distance(np.zeros(3), R1, np.zeros(3), R2)
    np.testing.assert_allclose(dR, expected, atol=1e-6)


def test_flipped_grasp_is_the_same_grasp():
    R = Rotation.random(10, random_state=3).as_matrix()
    dt, dR = grasp_distance(np.ones(3), R, np.ones(3), R @ GRIPPER_FLIP)
    np.testing.assert_allclose(dR, 0.0, atol=1e-6)
    np.testing.assert_allclose(dt, 0.0)


def test_pairwise_matches_elementwise():
    rng = np.random.default_rng(0)
    R1, R2 = Rotation.random(5, random_state=4).as_matrix(), Rotation.random(7, random_state=5).as_matrix()
    t1, t2 = rng.normal(size=(5, 3)), rng.normal(size=(7, 3))
    dt, dR = pairwise_grasp_distance(t1, R1, t2, R2)
    for i in range(5):
        e_dt, e_dR = grasp_distance(t1[i], R1[i], t2, R2)
        np.testing.assert_allclose(dt[i], e_dt)
        np.testing.assert_allclose(dR[i], e_dR, atol=1e-9)


def test_nms_matches_brute_force():
    rng = np.random.default_rng(7)
    n = 300
    t = rng.uniform(0, 0.1, (n, 3))
    R = Rotation.random(n, random_state=6).as_matrix()
    s = rng.uniform(size=n)
    kept = nms_indices(s, t, R)
    # brute force greedy
    dt, dR = pairwise_grasp_distance(t, R, t, R)
    order, alive, ref = np.argsort(-s, kind="stable"), np.ones(n, bool), []
    for i in order:
        if alive[i]:
            ref.append(i)
            alive &= ~((dt[i] < 0.03) & (dR[i] < np.deg2rad(30)))
    assert list(kept) == ref


def test_invert_pose():
    T = make_pose(Rotation.random(random_state=8).as_matrix(), [0.1, -0.2, 0.3])
    np.testing.assert_allclose(invert_pose(T) @ T, np.eye(4), atol=1e-12)


def test_project_points_pinhole_and_behind_camera():
    from tracking_zoo.geometry import project_points

    K = np.array([[500.0, 0.0, 320.0], [0.0, 400.0, 180.0], [0.0, 0.0, 1.0]])
    uv = project_points(K, np.array([[0.1, -0.2, 2.0], [0.0, 0.0, -1.0], [0.3, 0.3, 0.0]]))
    np.testing.assert_allclose(uv[0], [320.0 + 25.0, 180.0 - 40.0])
    assert np.isnan(uv[1:]).all()
