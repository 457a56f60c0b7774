"""The PointNet++ backbone: output shapes, seed indices, prefix sampling, gradients."""

from __future__ import annotations

import numpy as np
import torch

from tracking_zoo.pointnet.backbone import BackboneConfig, Pointnet2Backbone


def _small() -> BackboneConfig:
    return BackboneConfig(
        npoints=[128, 64, 32, 16],
        radii=[0.04, 0.1, 0.2, 0.3],
        nsamples=[8, 8, 4, 4],
        sa_mlps=[[16, 32], [32, 32], [32, 32], [32, 32]],
        fp_mlps=[[32], [32]],
    )


def test_backbone_shapes_and_seed_indices() -> None:
    torch.manual_seed(0)
    xyz = torch.rand(2, 600, 3) * 0.3 + torch.tensor([0.0, 0.0, 0.4])
    net = Pointnet2Backbone(_small()).eval()
    out = net(xyz)
    assert out["fp2_features"].shape == (2, 32, 64)
    assert out["fp2_xyz"].shape == (2, 64, 3)
    assert out["global_feature"].shape == (2, 32)
    assert out["sa4_features"].shape == (2, 32, 16)
    # the seeds are the input points at fp2_inds
    seeds = torch.gather(xyz, 1, out["fp2_inds"][..., None].expand(-1, -1, 3))
    assert torch.equal(seeds, out["fp2_xyz"])
    torch.testing.assert_close(out["global_feature"], out["sa4_features"].max(-1).values)
    # point counts may change at call time without touching the weights
    out2 = net(xyz, npoints=[256, 128, 32, 16])
    assert out2["fp2_features"].shape == (2, 32, 128)


def test_backbone_backpropagates() -> None:
    xyz = torch.rand(1, 300, 3) * 0.3 + 0.2
    net = Pointnet2Backbone(_small()).train()
    out = net(xyz)
    (out["fp2_features"].mean() + out["global_feature"].mean()).backward()
    grads = [p.grad for p in net.parameters()]
    assert all(g is not None and np.isfinite(g.numpy()).all() for g in grads)
    assert sum(float(g.abs().sum()) for g in grads) > 0


def test_shared_mlp_eval_folds_batch_norm_exactly() -> None:
    from tracking_zoo.pointnet.backbone import SharedMLP

    torch.manual_seed(1)
    mlp = SharedMLP([5, 7, 3]).train()
    for _ in range(3):  # populate running statistics
        mlp(torch.randn(50, 5) * 2 + 1)
    mlp.eval()
    x = torch.randn(4, 6, 5)
    ref = x.reshape(-1, 5)
    for lin, bn in zip(mlp.linears, mlp.norms):
        ref = torch.relu(bn(lin(ref)))  # bn in eval mode uses the running stats
    torch.testing.assert_close(mlp(x), ref.reshape(4, 6, 3), atol=1e-5, rtol=1e-5)
