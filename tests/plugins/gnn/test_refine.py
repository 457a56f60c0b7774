import torch
from scipy.spatial.transform import Rotation

from tz_gnn.refine import Refiner, causal_mask, rotation_from_6d, rotation_to_6d, sinusoidal_encoding


def test_6d_round_trip():
    R = torch.tensor(Rotation.random(50, random_state=0).as_matrix(), dtype=torch.float64)
    back = rotation_from_6d(rotation_to_6d(R))
    assert torch.allclose(back, R, atol=1e-10)
    # any (non-degenerate) 6D code gives a proper rotation
    Q = rotation_from_6d(torch.randn(20, 6, dtype=torch.float64))
    assert torch.allclose(Q.transpose(-1, -2) @ Q, torch.eye(3, dtype=torch.float64).expand(20, 3, 3), atol=1e-10)
    assert torch.allclose(torch.linalg.det(Q), torch.ones(20, dtype=torch.float64))


def test_causal_mask_and_encoding():
    m = causal_mask(4)
    assert m.tolist() == [[True, False, False, False], [True, True, False, False], [True, True, True, False], [True] * 4]
    pe = sinusoidal_encoding(torch.arange(5), 8)
    assert pe.shape == (5, 8) and torch.allclose(pe[0], torch.tensor([0, 1.0] * 4))


def _inputs(T=4):
    torch.manual_seed(1)
    ref, seq = torch.randn(3, 32), torch.randn(3, T, 32)
    R = torch.tensor(Rotation.random(3 * T, random_state=2).as_matrix(), dtype=torch.float32).reshape(3, T, 3, 3)
    t = torch.randn(3, T, 3) * 0.1
    return ref, seq, R, t


def _randomise_heads(net):
    for head in (net.to_rot, net.to_t):
        torch.nn.init.normal_(head[-1].weight, std=0.1)


def test_a_future_frame_cannot_change_a_past_output():
    net = Refiner(32, 32, layers=2, heads=4).eval()
    _randomise_heads(net)
    ref, seq, R, t = _inputs()
    R1, t1 = net(ref, seq, R, t)
    seq2, t2in = seq.clone(), t.clone()
    seq2[:, -1] += 5.0
    t2in[:, -1] += 0.2
    R2, t2 = net(ref, seq2, R, t2in)
    assert torch.allclose(R1[:, :-1], R2[:, :-1], atol=1e-6) and torch.allclose(t1[:, :-1], t2[:, :-1], atol=1e-6)
    assert not torch.allclose(R1[:, -1], R2[:, -1])
    # while a past frame does change the future
    seq3 = seq.clone()
    seq3[:, 0] += 5.0
    R3, _ = net(ref, seq3, R, t)
    assert not torch.allclose(R1[:, -1], R3[:, -1])


def test_fresh_refiner_is_the_identity_and_outputs_rotations():
    net = Refiner(32, 32, layers=1, heads=4)
    ref, seq, R, t = _inputs()
    R1, t1 = net(ref, seq, R, t)
    assert torch.allclose(R1, R, atol=1e-5) and torch.allclose(t1, t, atol=1e-6)
    _randomise_heads(net)
    R2, _ = net(ref, seq, R, t)
    assert torch.allclose(R2.transpose(-1, -2) @ R2, torch.eye(3).expand_as(R2), atol=1e-5)


def test_refiner_learns_a_correction_its_inputs_reveal():
    """The refiner is trainable: when every input pose is off by the same rotation and shift, the
    transformation loss drives it to undo most of the offset within about a hundred steps."""
    from tz_gnn.loss import transformation_loss

    torch.manual_seed(0)
    net = Refiner(16, 32, layers=1, heads=4)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    off_R = torch.tensor(Rotation.from_rotvec([0.15, -0.1, 0.05]).as_matrix(), dtype=torch.float32)
    off_t = torch.tensor([0.01, -0.005, 0.0])

    def batch():
        gt_R = torch.tensor(Rotation.random(32 * 3).as_matrix(), dtype=torch.float32).reshape(32, 3, 3, 3)
        gt_t = torch.randn(32, 3, 3) * 0.1
        R = gt_R @ off_R.T  # the refiner's output R @ dR recovers gt_R with dR = off_R
        t = gt_t - torch.einsum("btij,j->bti", R, off_t)
        return torch.randn(32, 16), torch.randn(32, 3, 16), R, t, gt_R, gt_t

    def error(R, gt_R):
        cos = ((R.transpose(-1, -2) @ gt_R).diagonal(dim1=-2, dim2=-1).sum(-1) - 1) / 2
        return torch.rad2deg(torch.arccos(cos.clamp(-1, 1))).mean().item()

    ref, seq, R, t, gt_R, gt_t = batch()
    before = error(net(ref, seq, R, t)[0], gt_R)
    for _ in range(120):
        b = batch()
        out = net(*b[:4])
        loss = transformation_loss(out[0], out[1], b[4], b[5])
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        after = error(net(ref, seq, R, t)[0], gt_R)
    print(f"rotation error {before:.2f} -> {after:.2f} deg")
    assert before > 9.0 and after < 0.3 * before
