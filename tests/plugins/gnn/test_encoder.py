import sys

import numpy as np
import torch

from tz_gnn.encoder import PointEncoder, farthest_point_sample, interpolate


def test_open3d_fps_gives_the_same_set_as_the_reference_loop(monkeypatch):
    x = torch.as_tensor(np.random.default_rng(1).random((2, 600, 3)).astype(np.float32))
    fast = farthest_point_sample(x, 100)
    monkeypatch.setitem(sys.modules, "open3d", None)  # forces the numpy loop
    slow = farthest_point_sample(x, 100)
    assert fast.shape == slow.shape == (2, 100)
    for b in range(2):
        assert set(fast[b].tolist()) == set(slow[b].tolist()) and 0 in set(fast[b].tolist())


def test_interpolation_is_exact_at_a_source_point_and_encoder_shapes():
    xyz = torch.rand(1, 50, 3)
    feats = torch.rand(1, 50, 4)
    got = interpolate(xyz[:, 7:8], xyz, feats)
    assert torch.allclose(got[0, 0], feats[0, 7], atol=1e-4)
    enc = PointEncoder(out_dim=16, sa1=64, sa2=16)
    c, seeds, glob = enc(torch.rand(2, 300, 3), torch.rand(2, 300, 3))
    assert c.shape == (2, 64, 3) and seeds.shape == (2, 64, 16) and glob.shape == (2, 16)
