from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tz_gnn.align import ReferenceAligner


def _scene(T_obj=np.eye(4)):
    """A table (z = 0.5 m plane, 30 cm square) and an L-shaped block on it (moved by T_obj), 2 mm spacing."""
    g = np.arange(-0.15, 0.15, 0.002)
    x, y = np.meshgrid(g, g)
    table = np.stack([x.ravel(), y.ravel(), np.full(x.size, 0.5)], 1)
    a = np.arange(0.0, 0.06, 0.002)
    b = np.arange(0.0, 0.03, 0.002)
    faces = []
    for u, v in ((a, a), (a, b), (b, a)):
        U, V = np.meshgrid(u, v)
        faces.append((U.ravel(), V.ravel()))
    top = np.stack([faces[0][0], faces[0][1], np.full(faces[0][0].size, 0.47)], 1)  # towards the camera (-z)
    side1 = np.stack([faces[1][0], np.zeros(faces[1][0].size), 0.5 - faces[1][1]], 1)
    side2 = np.stack([np.zeros(faces[2][1].size), faces[2][0], 0.5 - faces[2][1]], 1)
    block = np.concatenate([top, side1, side2]) - [0.03, 0.03, 0.0]
    c = np.array([0.0, 0.0, 0.485])
    block = (block - c) @ T_obj[:3, :3].T + c + T_obj[:3, 3]
    return np.concatenate([table, block])


def _motion(deg, axis, shift):
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.deg2rad(deg) * np.asarray(axis, float) / np.linalg.norm(axis)).as_matrix()
    T[:3, 3] = shift
    return T


def _about(c, T):
    """T applied about the point c (3,) (the block's centre)."""
    A, B = np.eye(4), np.eye(4)
    A[:3, 3], B[:3, 3] = c, -c
    return A @ T @ B


def test_icp_recovers_the_block_motion_from_a_rough_start_and_ignores_the_table():
    c = np.array([0.0, 0.0, 0.485])
    move = _motion(8.0, [0, 0, 1], [0.02, -0.01, 0.0])
    al = ReferenceAligner(_scene(), c[None], radius=0.06, voxel=0.003, dist=0.015)
    assert al.plane is not None
    truth = _about(c, move)
    start = _about(c, _motion(3.0, [0, 0, 1], [0.012, -0.004, 0.0]))  # what the correspondences said
    a = al.align(_scene(move), np.array([0]), start[None])
    dR = np.degrees(Rotation.from_matrix(a.T[0, :3, :3] @ truth[:3, :3].T).magnitude())
    assert dR < 1.0 and np.linalg.norm(a.T[0, :3, 3] - truth[:3, 3]) < 0.003
    assert a.fitness[0] > 0.9
    # the start was far enough off for the alignment to matter
    assert np.degrees(Rotation.from_matrix(start[:3, :3] @ truth[:3, :3].T).magnitude()) > 4.0


def test_point_to_point_first_keeps_icp_from_diverging_off_a_start_2_cm_away():
    c = np.array([0.0, 0.0, 0.485])
    move = _motion(20.0, [0, 0, 1], [0.03, -0.02, 0.0])
    truth = _about(c, move)
    start = _about(c, _motion(25.0, [0, 0.2, 1], [0.045, -0.005, 0.0]))  # 2.1 cm and 5 deg off
    err = {}
    for p2p in (False, True):
        al = ReferenceAligner(_scene(), c[None], radius=0.06, voxel=0.003, dist=0.015, point_to_point=p2p)
        a = al.align(_scene(move), np.array([0]), start[None])
        err[p2p] = (np.linalg.norm(a.T[0, :3, 3] - truth[:3, 3]), a.fitness[0])
    assert err[True][0] < 0.002 and err[True][1] > 0.9
    assert err[False][0] > 0.05 and err[False][1] < 0.1  # point-to-plane alone runs off (what the pass is for)


def test_without_point_to_plane_a_partial_real_view_stays_aligned_from_its_truth():
    """partial_view.npz: a real pair from the public-detections data (seen_0000, target 9, frame 19; the
    reference frame's and that frame's points within 20 cm of the target, reference camera frame, float32)
    and the object's true motion. Only 0.66 of the neighbourhood lies within 5 mm of the cloud there; the
    point-to-plane pass slides off the truth, a second point-to-point pass does not."""
    d = np.load(Path(__file__).with_name("partial_view.npz"))
    G, M = d["grasp"], d["motion"]
    err = {}
    for plane in (True, False):
        al = ReferenceAligner(d["reference"].astype(float), d["centre"][None], radius=0.06, voxel=0.005, dist=0.015,
                              point_to_plane=plane)
        assert al.check(d["frame"].astype(float), np.array([0]), M[None], 0.005)[0] < 0.7  # a partial view
        a = al.align(d["frame"].astype(float), np.array([0]), M[None])
        err[plane] = (np.linalg.norm((a.T[0] @ G)[:3, 3] - (M @ G)[:3, 3]), a.fitness[0])
    assert err[False][0] < 0.01 and err[False][1] > 0.7
    assert err[True][0] > 0.03 and err[True][1] < 0.3


def test_nothing_to_align_keeps_the_start_with_zero_fitness():
    c = np.array([[0.0, 0.0, 0.485], [1.0, 1.0, 1.0]])  # the second target has no points near it
    al = ReferenceAligner(_scene(), c, radius=0.06, voxel=0.003, dist=0.015)
    start = np.stack([np.eye(4), np.eye(4)])
    a = al.align(_scene(), np.array([1]), start[1:])
    assert a.fitness.tolist() == [0.0] and np.allclose(a.T[0], np.eye(4))
    empty = al.align(np.zeros((0, 3)), np.array([0]), start[:1])
    assert empty.fitness.tolist() == [0.0]


def test_the_table_plane_does_not_depend_on_open3d_draws_made_before():
    import open3d as o3d

    c = np.array([[0.0, 0.0, 0.485]])
    pts = _scene()
    pts[:, 2] += np.random.default_rng(0).normal(0.0, 0.002, len(pts))  # a noisy table: each RANSAC draw fits another plane
    first = ReferenceAligner(pts, c, radius=0.06, voxel=0.003, dist=0.015).plane
    o3d.utility.random.seed(123)  # another plugin (pose6d) seeds and draws from the same generator
    o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts)).segment_plane(0.01, 3, 50)
    again = ReferenceAligner(pts, c, radius=0.06, voxel=0.003, dist=0.015).plane
    assert np.array_equal(first[0], again[0]) and first[1] == again[1]


def test_check_scores_a_placement_without_moving_it():
    c = np.array([0.0, 0.0, 0.485])
    move = _motion(8.0, [0, 0, 1], [0.02, -0.01, 0.0])
    al = ReferenceAligner(_scene(), c[None], radius=0.06, voxel=0.003, dist=0.015)
    truth, off = _about(c, move), _about(c, _motion(8.0, [0, 0, 1], [0.032, -0.01, 0.0]))  # 1.2 cm off
    share = al.check(_scene(move), np.array([0, 0]), np.stack([truth, off]), 0.005)
    assert share[0] > 0.95 and share[1] < 0.8
    assert al.check(np.zeros((0, 3)), np.array([0]), truth[None], 0.005).tolist() == [0.0]


def _slab(shift_x: float = 0.0):
    """A table (z = 0.5 m, 40 cm square, grey) and a flat slab top (z = 0.47 m, 24 cm square, 2 mm spacing)
    whose colour varies along x (period 4 cm), the slab moved by shift_x along x: points (N, 3), colours (N, 3).
    Within 6 cm of its centre the slab's geometry is the same under any slide along it; only colour tells."""
    g = np.arange(-0.2, 0.2, 0.002)
    x, y = np.meshgrid(g, g)
    table = np.stack([x.ravel(), y.ravel(), np.full(x.size, 0.5)], 1)
    s = np.arange(-0.12, 0.12, 0.002)
    u, v = np.meshgrid(s, s)
    top = np.stack([u.ravel() + shift_x, v.ravel(), np.full(u.size, 0.47)], 1)
    wave = 0.5 + 0.4 * np.sin(2 * np.pi * u.ravel() / 0.04)
    cols = np.concatenate([np.full((len(table), 3), 0.5), np.stack([wave, wave, np.full(u.size, 0.3)], 1)])
    return np.concatenate([table, top]), cols


def test_colour_check_tells_a_slid_placement_that_fits_the_shape_as_well():
    c = np.array([[0.0, 0.0, 0.47]])
    ref, ref_cols = _slab()
    now, now_cols = _slab(0.008)
    truth, slid = np.eye(4), np.eye(4)
    truth[0, 3] = 0.008
    al = ReferenceAligner(ref, c, radius=0.06, voxel=0.003, dist=0.015, colors=ref_cols)
    shape = al.check(now, np.array([0, 0]), np.stack([truth, slid]), 0.005)
    assert shape.min() > 0.95  # the shape alone fits both
    coloured = al.check(now, np.array([0, 0]), np.stack([truth, slid]), 0.005, colors=now_cols, colour_tol=0.15)
    assert coloured[0] > 0.95 and coloured[1] < 0.6
    with pytest.raises(ValueError):
        al.check(now, np.array([0]), truth[None], 0.005, colour_tol=0.15)  # the cloud's colours are needed
    with pytest.raises(ValueError):
        ReferenceAligner(ref, c, radius=0.06, voxel=0.003, dist=0.015).check(
            now, np.array([0]), truth[None], 0.005, colors=now_cols, colour_tol=0.15)  # and the reference's
