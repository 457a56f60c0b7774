"""The network's grouping: the k-d tree (CPU) and dense (GPU) paths agree, with the package's semantics."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from tz_contact_graspnet import model
from tz_contact_graspnet.model import MAX_NEIGHBOURS, first_pairs_kdtree, pairs_dense, ball_groups


def _cloud(n: int = 3000) -> torch.Tensor:
    return torch.from_numpy(np.random.default_rng(0).uniform(-0.1, 0.1, (n, 3)).astype(np.float32))


@pytest.mark.parametrize("block", [256, 4096])  # several blocks of point order, and one
def test_kdtree_pairs_are_each_centres_first_dense_pairs(monkeypatch, block):
    monkeypatch.setattr(model, "POINT_BLOCK", block)
    pos = _cloud()
    centres = pos[:200]
    rows, cols = first_pairs_kdtree(pos, centres, 0.03, 16)
    d_rows, d_cols, dist = pairs_dense(pos, centres, 0.03)
    keep = dist < 0.03
    d_rows, d_cols = d_rows[keep], d_cols[keep]
    for i in range(len(centres)):
        want = np.sort(d_cols[d_rows == i])
        got = cols[rows == i]
        assert len(got) >= min(16, len(want))
        np.testing.assert_array_equal(got, want[: len(got)])  # a prefix in point order


@pytest.mark.parametrize("block", [256, 4096])
def test_groups_are_the_first_in_point_order_plus_source_point_i(monkeypatch, block):
    monkeypatch.setattr(model, "POINT_BLOCK", block)
    pos = _cloud()
    centres = pos[1000:1100]
    (g,) = ball_groups(pos, centres, [0.04])
    assert g.shape == (100, MAX_NEIGHBOURS + 1)
    d = torch.cdist(centres.double(), pos.double()).numpy()
    for i in range(len(centres)):
        inside = np.nonzero(d[i] < 0.04)[0]
        first = inside[:MAX_NEIGHBOURS]
        row = g[i].numpy()
        assert set(row.tolist()) == set(first.tolist()) | {i}  # PointNetConv's self-loop joins source point i
        np.testing.assert_array_equal(row[: len(first)], first)
