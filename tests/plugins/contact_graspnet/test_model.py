"""The network's grouping: the k-d tree (CPU) and dense (GPU) paths agree, with the package's semantics."""

from __future__ import annotations

import numpy as np
import torch

from tz_contact_graspnet.model import MAX_NEIGHBOURS, _pairs_dense, _pairs_kdtree, ball_groups


def _cloud(n: int = 3000) -> torch.Tensor:
    return torch.from_numpy(np.random.default_rng(0).uniform(-0.1, 0.1, (n, 3)).astype(np.float32))


def test_dense_and_kdtree_pairs_agree():
    pos = _cloud()
    centres = pos[:200]
    a, b = _pairs_kdtree(pos, centres, 0.03), _pairs_dense(pos, centres, 0.03)
    ka = np.lexsort((a[1], a[0]))
    kb = np.lexsort((b[1], b[0]))
    np.testing.assert_array_equal(a[0][ka], b[0][kb])
    np.testing.assert_array_equal(a[1][ka], b[1][kb])
    np.testing.assert_allclose(a[2][ka], b[2][kb], atol=1e-12)


def test_groups_are_the_first_in_point_order_plus_source_point_i():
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
