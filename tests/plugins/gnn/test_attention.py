import torch

from tz_gnn.attention import AttentionalGNN, correspondence_scores


def test_shapes_and_layer_layout():
    gnn = AttentionalGNN(32, rounds=2, heads=4)
    assert gnn.kinds == ["self", "cross", "self", "cross"]
    a, b = torch.randn(1, 7, 32), torch.randn(1, 11, 32)
    da, db = gnn(a, b)
    S = correspondence_scores(da, db)
    assert da.shape == (1, 7, 32) and db.shape == (1, 11, 32) and S.shape == (1, 7, 11)
    assert torch.allclose(S, da @ db.transpose(1, 2) / 32, atol=1e-6)


def test_permuting_the_detections_permutes_the_scores():
    torch.manual_seed(0)
    gnn = AttentionalGNN(32, rounds=2, heads=4).eval()
    a, b = torch.randn(1, 5, 32), torch.randn(1, 9, 32)
    perm = torch.randperm(9)
    S = correspondence_scores(*gnn(a, b))
    Sp = correspondence_scores(*gnn(a, b[:, perm]))
    assert torch.allclose(S[:, :, perm], Sp, atol=1e-5)


def test_cross_attention_lets_the_other_set_change_the_descriptors():
    torch.manual_seed(0)
    gnn = AttentionalGNN(32, rounds=1, heads=4).eval()
    a = torch.randn(1, 5, 32)
    da1, _ = gnn(a, torch.randn(1, 9, 32))
    da2, _ = gnn(a, torch.randn(1, 9, 32))
    assert not torch.allclose(da1, da2)
