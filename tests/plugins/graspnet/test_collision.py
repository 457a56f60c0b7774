"""Model-free collision filter against the official dense formulation (M x N x 3 masks)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from tracking_zoo.grasps import GraspGroup
from tz_graspnet.collision import collision_mask, voxel_downsample


def _reference(scene: np.ndarray, g: GraspGroup, vs: float, approach: float, thresh: float) -> np.ndarray:
    fl, fw = 0.06, 0.01
    T, R = g.translations, g.rotation_matrices
    h, w, d = g.heights[:, None], g.widths[:, None], g.depths[:, None]
    p = np.matmul(scene[None] - T[:, None], R)  # (M, N, 3)
    m1 = (p[..., 2] > -h / 2) & (p[..., 2] < h / 2)
    m2 = (p[..., 0] > d - fl) & (p[..., 0] < d)
    m3 = p[..., 1] > -(w / 2 + fw)
    m4 = p[..., 1] < -w / 2
    m5 = p[..., 1] < (w / 2 + fw)
    m6 = p[..., 1] > w / 2
    m7 = (p[..., 0] <= d - fl) & (p[..., 0] > d - fl - fw)
    m8 = (p[..., 0] <= d - fl - fw) & (p[..., 0] > d - fl - fw - approach)
    hit = (m1 & m2 & m3 & m4) | (m1 & m2 & m5 & m6) | (m1 & m3 & m5 & m7) | (m1 & m3 & m5 & m8)
    vol = (2 * h * fl * fw + h * (w + 2 * fw) * fw + h * (w + 2 * fw) * approach).ravel() / vs**3
    return hit.sum(1) / (vol + 1e-6) > thresh


def test_matches_dense_reference() -> None:
    rng = np.random.default_rng(0)
    box = rng.uniform([-0.03, -0.03, 0.5], [0.03, 0.03, 0.56], (3000, 3))
    table = np.c_[rng.uniform(-0.2, 0.2, (4000, 2)), np.full(4000, 0.58)]
    pts = np.concatenate([box, table])
    m = 300
    R = Rotation.random(m, random_state=1).as_matrix()
    t = rng.uniform([-0.06, -0.06, 0.47], [0.06, 0.06, 0.59], (m, 3))
    g = GraspGroup.from_parts(R, t, widths=rng.uniform(0.02, 0.1, m), depths=rng.choice([0.01, 0.02, 0.03, 0.04], m))
    got = collision_mask(pts, g, 0.01, 0.05, 0.01)
    ref = _reference(voxel_downsample(pts, 0.01), g, 0.01, 0.05, 0.01)
    assert 0.1 < ref.mean() < 0.95  # the case has both outcomes
    np.testing.assert_array_equal(got, ref)


def test_free_space_grasp_does_not_collide_and_embedded_one_does() -> None:
    rng = np.random.default_rng(2)
    pts = rng.uniform([-0.05, -0.05, 0.5], [0.05, 0.05, 0.6], (5000, 3))
    R = np.eye(3)[None].repeat(2, 0)
    g = GraspGroup.from_parts(R, np.array([[0.0, 0.0, 0.55], [1.0, 1.0, 0.55]]), widths=0.05)
    assert collision_mask(pts, g).tolist() == [True, False]
