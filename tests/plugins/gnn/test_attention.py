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


def test_padded_sets_with_masks_score_like_the_sets_alone():
    """Batching sets of different sizes: padding marked invalid changes nothing real."""
    torch.manual_seed(0)
    gnn = AttentionalGNN(32, rounds=2, heads=4).eval()
    sizes = [(3, 5), (6, 2)]
    a, b = torch.randn(2, 6, 32), torch.randn(2, 5, 32)
    va = torch.tensor([[True] * 3 + [False] * 3, [True] * 6])
    vb = torch.tensor([[True] * 5, [True] * 2 + [False] * 3])
    S = correspondence_scores(*gnn(a, b, va, vb))
    for i, (na, nb) in enumerate(sizes):
        alone = correspondence_scores(*gnn(a[i : i + 1, :na], b[i : i + 1, :nb]))
        assert torch.allclose(S[i, :na, :nb], alone[0], atol=1e-5)
    assert not torch.allclose(correspondence_scores(*gnn(a, b))[1, :6, :2], S[1, :6, :2], atol=1e-3)


def test_masked_sets_give_bit_for_bit_what_the_padded_layers_give():
    """With masks the layers run on the real rows only; on the real entries that must be exactly what
    every layer over the whole padded tensors gives (the tracker's outputs do not change with it)."""
    torch.manual_seed(0)
    gnn = AttentionalGNN(32, rounds=2, heads=4).eval()
    a, b = torch.randn(3, 40, 32), torch.randn(3, 50, 32)
    va = torch.arange(40)[None] < torch.tensor([[40], [17], [29]])
    vb = torch.arange(50)[None] < torch.tensor([[50], [50], [8]])
    with torch.inference_mode():
        S = correspondence_scores(*gnn(a, b, va, vb))
        x, y = a, b
        for kind, layer in zip(gnn.kinds, gnn.layers):
            sx, sy, mx, my = (x, y, va, vb) if kind == "self" else (y, x, vb, va)
            x, y = layer(x, sx, mx), layer(y, sy, my)
        padded = correspondence_scores(gnn.final_proj(x), gnn.final_proj(y))
    real = va[:, :, None] & vb[:, None, :]
    assert torch.equal(S[real], padded[real])
