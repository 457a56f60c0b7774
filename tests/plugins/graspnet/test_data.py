"""The training set: compact label files, table collision, tolerance, samples from a small hand-made scene."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tracking_zoo.errors import DataError
from tz_graspnet import data as D
from tz_graspnet.labels import SceneLabels
from tz_graspnet.views import grasp_views, viewpoint_to_matrix_np

V, A = 12, 4


def _table(rng: np.random.Generator, p: int = 20) -> D.ObjectTable:
    views = grasp_views(V)
    angles = np.arange(A) * np.pi / A
    rot = viewpoint_to_matrix_np(np.repeat(-views, A, 0), np.tile(angles, V)).reshape(V, A, 3, 3).astype(np.float32)
    mu = np.where(rng.random((p, V, A, 4)) < 0.5, rng.choice([0.2, 0.4, 1.2], (p, V, A, 4)), 0).astype(np.float32)
    pts = rng.uniform([-0.03, -0.03, 0.0], [0.03, 0.03, 0.06], (p, 3)).astype(np.float32)
    return D.ObjectTable(pts, angles.astype(np.float32), np.array([0.01, 0.02, 0.03, 0.04], np.float32), mu,
                         rng.uniform(0.01, 0.1, mu.shape).astype(np.float32), np.zeros(mu.shape, np.float32), rot)


def test_table_round_trip(tmp_path: Path) -> None:
    t = _table(np.random.default_rng(0))
    t.tolerance = D.tolerance_labels(t.points, t.mu > 0)
    D.save_table(tmp_path / "o.npz", t)
    back = D.load_table(tmp_path / "o.npz")
    np.testing.assert_allclose(back.mu, t.mu, atol=1e-6)
    np.testing.assert_allclose(back.widths, t.widths, atol=6e-5)
    np.testing.assert_allclose(back.tolerance, t.tolerance, atol=6e-5)
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(DataError, match="bad.npz"):
        D.load_table(tmp_path / "bad.npz")


def test_table_collision_matches_sampled_gripper() -> None:
    """Brute force: sample the finger and base boxes densely and test world z < 0."""
    rng = np.random.default_rng(1)
    t = _table(rng, p=8)
    obj = np.eye(4)
    obj[:3, :3] = Rotation.from_euler("xy", [0.3, -0.2]).as_matrix()
    obj[:3, 3] = [0.0, 0.0, 0.02]
    cam = np.eye(4)
    got = D.table_collision(t, obj, cam)
    g = np.linspace(0, 1, 6)
    unit = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    for p in range(len(t.points)):
        for v in range(V):
            for a in range(A):
                for d in range(4):
                    w, dep = t.widths[p, v, a, d] / 2, t.depths[d]
                    boxes = [([dep - 0.06, -w - 0.01, -0.01], [dep, -w, 0.01]), ([dep - 0.06, w, -0.01], [dep, w + 0.01, 0.01]),
                             ([dep - 0.07, -w - 0.01, -0.01], [dep - 0.06, w + 0.01, 0.01])]
                    pts = np.concatenate([np.array(lo) + unit * (np.array(hi) - np.array(lo)) for lo, hi in boxes])
                    world = (pts @ t.rotations[v, a].T + t.points[p]) @ obj[:3, :3].T + obj[:3, 3]
                    assert got[p, v, a, d] == (world[:, 2].min() < 0), (p, v, a, d)
    assert 0.05 < got.mean() < 0.95
    cells = np.nonzero(t.mu > 0)
    np.testing.assert_array_equal(D.table_collision_at(t, obj, cam, cells), got[cells])


def test_tolerance_labels() -> None:
    pts = np.array([[0, 0, 0], [0.005, 0, 0], [0.2, 0, 0]], np.float32)
    ok = np.zeros((3, 1, 1, 2), bool)
    ok[:, 0, 0, 0] = True  # feasible everywhere: a point with company keeps its tolerance up to 5 cm
    ok[0, 0, 0, 1] = True  # feasible at point 0 only: half of its 1 cm ball -> 1 cm, not more
    tol = D.tolerance_labels(pts, ok)
    assert tol[:, 0, 0, 0].tolist() == pytest.approx([0.05, 0.05, 0.05])
    assert tol[:, 0, 0, 1].tolist() == pytest.approx([0.05, 0.0, 0.0])


def test_sample_from_a_small_scene(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    t = _table(rng)
    D.save_table(tmp_path / "labels" / "thing.npz", t)
    pose = np.eye(4)
    pose[:3, 3] = [0.0, 0.0, 0.6]
    obj_pts = t.points[:10] + pose[:3, 3]  # only half of the grasp points are observed
    table = np.c_[rng.uniform(-0.2, 0.2, (500, 2)), np.full(500, 0.65)]
    pts = np.concatenate([table, obj_pts])[None]
    ids = np.r_[np.zeros(500), np.ones(10)].astype(np.uint8)[None]
    (tmp_path / "scenes").mkdir()
    np.savez(tmp_path / "scenes" / "train_0000.npz", points=np.round(pts / D.POINT_SCALE).astype(np.int16),
             point_object_ids=ids, object_ids=np.array([1]), object_names=np.array(["thing"]),
             object_poses=pose[None, None], camera_poses=np.eye(4)[None])
    (tmp_path / "manifest.json").write_text(json.dumps({"format_version": D.DATA_FORMAT_VERSION}))
    ts = D.TrainingSet(tmp_path, num_points=300)
    frames = ts.frames("train")
    assert frames == [(tmp_path / "scenes" / "train_0000.npz", 0)]
    cloud, labels, info = ts.sample(*frames[0], rng)
    assert cloud.shape == (300, 3) and isinstance(labels, SceneLabels)
    assert labels.objectness.shape == (300,) and set(labels.objectness.tolist()) <= {0, 1}
    (obj,) = labels.objects
    # grasp points farther than 1 cm from the observed object points are dropped
    near = np.linalg.norm(t.points[:, None] - t.points[None, :10], axis=-1).min(1) < 0.01
    assert 10 <= near.sum() < len(t.points)
    np.testing.assert_allclose(obj.points.numpy(), t.points[near], atol=1e-6)
    assert obj.scores.shape == (near.sum(), V, A, 4) and obj.widths.shape == obj.scores.shape
    np.testing.assert_allclose(obj.scores.numpy(), t.mu[near], atol=1e-6)  # 0.6 m above the table: nothing collides
    with pytest.raises(DataError, match="no manifest"):
        D.TrainingSet(tmp_path / "nothing", 100)
