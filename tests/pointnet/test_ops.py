"""Point operators against brute-force references written from the CUDA kernels' semantics."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from tracking_zoo.pointnet import ops


def _cloud(n: int, seed: int = 0) -> torch.Tensor:
    rng = np.random.default_rng(seed)
    return torch.from_numpy((rng.random((1, n, 3)) * 0.3 + [0.0, 0.0, 0.4]).astype(np.float32))


def _fps_ref(p: np.ndarray, m: int) -> list[int]:
    """The kernel's loop, one point at a time."""
    dist = [1e10] * len(p)
    out, last = [0], 0
    for _ in range(1, m):
        best, besti = -1.0, 0
        for k in range(len(p)):
            if float((p[k] ** 2).sum()) <= 1e-3:
                continue
            d = min(dist[k], float(((p[k] - p[last]) ** 2).sum()))
            dist[k] = d
            if d > best:
                best, besti = d, k
        last = besti
        out.append(last)
    return out


def _first_k_ref(hits: list[bool], k: int) -> list[int]:
    found = [i for i, h in enumerate(hits) if h][:k]
    if not found:
        return [0] * k
    return found + [found[0]] * (k - len(found))


@pytest.mark.parametrize("device_path", ["cpu", "torch"])
def test_fps_matches_reference_and_skips_origin(device_path: str) -> None:
    xyz = _cloud(300)
    xyz[0, 5] = 0.0  # near the origin: must never be picked
    ref = _fps_ref(xyz[0].numpy().astype(np.float64), 40)
    got = ops.furthest_point_sample(xyz, 40) if device_path == "cpu" else ops.furthest_point_sample_torch(xyz, 40)
    assert got.shape == (1, 40)
    assert got[0].tolist() == ref
    assert 5 not in got[0].tolist()


def test_fps_prefix_property() -> None:
    xyz = _cloud(500, 1)
    inds = ops.furthest_point_sample(xyz, 64)
    sub = ops.index_points(xyz, inds)
    assert ops.furthest_point_sample(sub, 32)[0].tolist() == list(range(32))


def _ball_ref(p: np.ndarray, c: np.ndarray, r: float, k: int) -> np.ndarray:
    return np.array([_first_k_ref([float(((q - ci) ** 2).sum()) < r * r for q in p], k) for ci in c])


@pytest.mark.parametrize("dense, block", [(False, 2048), (False, 37), (True, None)])  # 37: many blocks of point order
def test_ball_query_first_in_order(dense: bool, block: int | None, monkeypatch) -> None:
    if block:
        monkeypatch.setattr(ops, "POINT_BLOCK", block)
    xyz = _cloud(400, 2)
    centres = torch.cat([xyz[:, :20], torch.tensor([[[5.0, 5.0, 5.0]]])], dim=1)  # the last one is empty
    if dense:  # the GPU code path, run on CPU tensors in small chunks
        got = ops.ball_query_dense(0.06, 8, xyz, centres, chunk_elems=4000)
    else:
        got = ops.ball_query(0.06, 8, xyz, centres)
    ref = _ball_ref(xyz[0].double().numpy(), centres[0].double().numpy(), 0.06, 8)
    assert got.shape == (1, 21, 8)
    np.testing.assert_array_equal(got[0].numpy(), ref)
    assert got[0, -1].tolist() == [0] * 8


def test_first_k_in_order_dense_path() -> None:
    rng = np.random.default_rng(3)
    mask = rng.random((30, 50)) < 0.1
    mask[0] = False
    got = ops.first_k_in_order(torch.from_numpy(mask), 6).numpy()
    ref = np.array([_first_k_ref(list(row), 6) for row in mask])
    np.testing.assert_array_equal(got, ref)


def _rot(seed: int, n: int) -> torch.Tensor:
    from scipy.spatial.transform import Rotation

    return torch.from_numpy(Rotation.random(n, random_state=seed).as_matrix().astype(np.float32))


def test_cylinder_query_matches_reference() -> None:
    xyz = _cloud(600, 4)
    centres = xyz[:, :25]
    R = _rot(4, 25)[None]
    hmaxs = [0.01, 0.04]
    got = ops.cylinder_query(0.05, -0.02, hmaxs, 16, xyz, centres, R)
    p = xyz[0].double().numpy()
    for h, g in zip(hmaxs, got):
        ref = []
        for c, r in zip(centres[0].double().numpy(), R[0].double().numpy()):
            local = (p - c) @ r  # R^T (p - c), row form
            hits = (local[:, 1] ** 2 + local[:, 2] ** 2 < 0.05**2) & (local[:, 0] > -0.02) & (local[:, 0] < h)
            ref.append(_first_k_ref(list(hits), 16))
        np.testing.assert_array_equal(g[0].numpy(), np.array(ref))


def test_dense_paths_agree_with_kdtree_paths() -> None:
    """The chunked dense code (used on GPU) gives the same indices as the KD-tree code (CPU)."""
    xyz = _cloud(500, 5)
    centres = xyz[:, :40]
    R = _rot(5, 40)[None]
    np.testing.assert_array_equal(
        ops.ball_query(0.05, 10, xyz, centres).numpy(), ops.ball_query_dense(0.05, 10, xyz, centres, chunk_elems=5000).numpy()
    )
    kd = ops.cylinder_query(0.04, -0.02, [0.02, 0.03], 12, xyz, centres, R)
    dense = ops.cylinder_query_dense(0.04, -0.02, [0.02, 0.03], 12, xyz, centres, R, chunk_elems=5000)
    for a, b in zip(kd, dense):
        np.testing.assert_array_equal(a.numpy(), b.numpy())
    d1, i1 = ops.three_nn(xyz, centres)
    d2, i2 = ops.three_nn_dense(xyz, centres, chunk_elems=5000)
    np.testing.assert_array_equal(i1.numpy(), i2.numpy())
    np.testing.assert_allclose(d1.numpy(), d2.numpy(), atol=1e-5)


def test_grouping_and_gather_keep_gradients() -> None:
    feats = torch.randn(2, 4, 10, requires_grad=True)
    idx = torch.randint(0, 10, (2, 3, 5))
    g = ops.grouping_operation(feats, idx)
    assert g.shape == (2, 4, 3, 5)
    assert torch.equal(g[1, 2, 1, 3], feats[1, 2, idx[1, 1, 3]])
    sel = ops.gather_operation(feats, idx[:, :, 0])
    assert torch.equal(sel[0, :, 2], feats[0, :, idx[0, 2, 0]])
    rows = ops.index_points(feats.transpose(1, 2), idx)
    assert torch.equal(rows[1, 0, 4], feats[1, :, idx[1, 0, 4]])
    (g.sum() + sel.sum()).backward()
    assert feats.grad is not None and feats.grad.abs().sum() > 0


def test_three_nn_and_interpolate() -> None:
    unknown, known = _cloud(50, 6), _cloud(20, 7)
    dist, idx = ops.three_nn(unknown, known)
    d = torch.cdist(unknown[0].double(), known[0].double())
    ref_d, ref_i = d.sort(dim=1)
    np.testing.assert_array_equal(idx[0].numpy(), ref_i[:, :3].numpy())
    np.testing.assert_allclose(dist[0].numpy(), ref_d[:, :3].numpy(), atol=1e-6)
    feats = torch.randn(1, 5, 20)
    w = ops.inverse_distance_weights(dist)
    out = ops.three_interpolate(feats, idx, w)
    j = 7
    wj = 1.0 / (dist[0, j] + 1e-8)
    wj = wj / wj.sum()
    ref = (feats[0][:, idx[0, j]] * wj).sum(-1)
    torch.testing.assert_close(out[0, :, j], ref)
