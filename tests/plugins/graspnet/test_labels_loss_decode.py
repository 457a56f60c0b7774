"""Label processing shapes and semantics on a small scene; the loss; pred_decode."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from tz_graspnet import NetConfig
from tz_graspnet.decode import pred_decode
from tz_graspnet.labels import ObjectLabels, SceneLabels, match_grasp_view_and_label, process_grasp_labels
from tz_graspnet.loss import graspnet_loss
from tz_graspnet.model import GraspNet
from tz_graspnet.views import grasp_views

V, A, D = 20, 12, 4


def _cfg() -> NetConfig:
    return NetConfig(num_views=V, sa_npoints=[128, 64, 32, 16], sa_nsamples=[8, 8, 4, 4],
                     sa_mlps=[[16, 16], [16, 32], [32, 32], [32, 32]], fp_mlps=[[32], [32]], crop_nsample=8, crop_mlp=[16, 32])


def _object(rng: np.random.Generator, centre, p: int = 30) -> ObjectLabels:
    pose = np.eye(4, dtype=np.float32)
    pose[:3, 3] = centre
    mu = np.where(rng.random((p, V, A, D)) < 0.3, rng.choice([0.2, 0.4, 1.2], (p, V, A, D)), 0).astype(np.float32)
    f = lambda x: torch.from_numpy(np.asarray(x, np.float32))  # noqa: E731
    return ObjectLabels(f(rng.normal(0, 0.02, (p, 3))), f(pose), f(mu), f(rng.uniform(0.01, 0.12, (p, V, A, D))),
                        f(rng.uniform(0, 0.05, (p, V, A, D))))


def _scene(seed: int):
    rng = np.random.default_rng(seed)
    table = np.c_[rng.uniform(-0.2, 0.2, (300, 2)), np.full(300, 0.6)]
    obj = rng.normal([0.05, 0, 0.55], 0.02, (200, 3))
    pts = np.concatenate([table, obj]).astype(np.float32)
    objectness = torch.from_numpy(np.r_[np.zeros(300), np.ones(200)].astype(np.int64))
    return pts, SceneLabels(objectness, [_object(rng, [0.05, 0, 0.55]), _object(rng, [-0.1, 0, 0.57], 10)])


def test_process_and_match_label_shapes_and_values() -> None:
    torch.manual_seed(0)
    net = GraspNet(_cfg()).eval()
    scenes = [_scene(0), _scene(1)]
    xyz = torch.from_numpy(np.stack([s[0] for s in scenes]))
    labels = [s[1] for s in scenes]
    out = net.backbone(xyz)
    out = net.approach(out["fp2_features"], out)
    out = process_grasp_labels(out, labels, _cfg())
    ns = 64
    assert out["batch_grasp_point"].shape == (2, ns, 3)
    assert out["batch_grasp_view_rot"].shape == (2, ns, V, 3, 3)
    assert out["batch_grasp_label"].shape == (2, ns, V, A, D)
    assert out["batch_grasp_view_label"].shape == (2, ns, V)
    assert out["objectness_label"].shape == (2, 500)
    # every seed got the nearest grasp point over both objects
    objs = labels[0].objects
    all_pts = torch.cat([o.points + o.pose[:3, 3] for o in objs])
    nearest = torch.cdist(out["fp2_xyz"][0], all_pts).argmin(1)
    torch.testing.assert_close(out["batch_grasp_point"][0], all_pts[nearest])
    # labels: log(u_max / mu) with u_max = 1.2 where valid and width <= 0.1, else 0
    lab = out["batch_grasp_label"]
    vals = torch.unique(lab[lab > 0]).numpy()
    np.testing.assert_allclose(np.sort(vals), np.log(1.2 / np.array([0.4, 0.2])), rtol=1e-5)
    assert torch.all(lab[out["batch_grasp_width"] > 0.1] == 0)
    torch.testing.assert_close(out["batch_grasp_view_label"], lab.flatten(3).max(-1).values)
    # identity poses: template view v keeps the object's view v
    views = torch.from_numpy(grasp_views(V))
    torch.testing.assert_close(out["batch_grasp_view_rot"][0, 0, :, :, 0], -views, atol=1e-5, rtol=0)
    rot, out = match_grasp_view_and_label(out)
    assert rot.shape == (2, ns, 3, 3) and out["batch_grasp_score"].shape == (2, ns, A, D)
    top = out["grasp_top_view_inds"][1, 5]
    torch.testing.assert_close(out["batch_grasp_score"][1, 5], out["batch_grasp_label"][1, 5, top])


def test_loss_is_finite_and_trains() -> None:
    torch.manual_seed(0)
    net = GraspNet(_cfg()).train()
    scenes = [_scene(2), _scene(3)]
    xyz = torch.from_numpy(np.stack([s[0] for s in scenes]))
    opt = torch.optim.Adam(net.parameters(), 1e-2)
    losses = []
    for _ in range(6):
        out = net(xyz, labels=[s[1] for s in scenes])
        loss, parts = graspnet_loss(out)
        assert np.isfinite(list(parts.values())).all()
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(parts["loss"])
    assert losses[-1] < losses[0]


def test_pred_decode_picks_argmax_angle_and_depth() -> None:
    ns = 3
    out = {
        "grasp_score_pred": torch.zeros(1, A, ns, D),
        "grasp_angle_cls_pred": torch.zeros(1, A, ns, D),
        "grasp_width_pred": torch.full((1, A, ns, D), 0.05),
        "grasp_tolerance_pred": torch.full((1, A, ns, D), 0.025),
        "grasp_top_view_xyz": torch.tensor([[[0.0, 0.0, -1.0]] * ns]),
        "fp2_xyz": torch.tensor([[[0.0, 0.0, 0.5], [0.1, 0.0, 0.5], [0.0, 0.1, 0.5]]]),
        "objectness_score": torch.tensor([[[0.0, 1.0, 0.0], [1.0, 0.0, 1.0]]]),
    }
    out["grasp_angle_cls_pred"][0, 3, 0, :] = 5.0  # seed 0: angle class 3 at every depth
    out["grasp_score_pred"][0, 3, 0, 2] = 0.8  # ... best at depth index 2
    out["grasp_width_pred"][0, 3, 0, 2] = 0.2  # clamped to 0.1
    arr, obj = pred_decode(out)
    assert arr.shape == (1, ns, 17)
    g = arr[0, 0]
    assert g[0] == pytest.approx(0.8 * 0.025 / 0.05)
    assert g[1] == pytest.approx(0.1) and g[2] == pytest.approx(0.02) and g[3] == pytest.approx(0.03)
    R = g[4:13].reshape(3, 3)
    np.testing.assert_allclose(R[:, 0], [0, 0, 1], atol=1e-6)  # approach = -view
    assert np.arccos(np.clip(R[:, 1] @ [0, 1, 0], -1, 1)) == pytest.approx(3 * np.pi / 12, abs=1e-5)
    np.testing.assert_allclose(g[13:16], [0, 0, 0.5], atol=1e-7)
    assert g[16] == -1
    assert obj[0].tolist() == [True, False, True]


def test_objects_only_crops_give_the_same_object_seed_outputs() -> None:
    torch.manual_seed(1)
    net = GraspNet(_cfg()).eval()
    xyz = torch.rand(1, 600, 3) * 0.3

    def half_objects(_module, _inputs, out):  # seeds with x > 0.15 are "objects"
        x = out["fp2_xyz"][..., 0]
        out["objectness_score"] = torch.stack([0.15 - x, x - 0.15], dim=1)

    net.approach.register_forward_hook(half_objects)
    with torch.no_grad():
        full = net(xyz)
        part = net(xyz, objects_only=True)
    obj = (full["objectness_score"].argmax(1) == 1)[0]
    assert 0 < int(obj.sum()) < obj.numel()  # a random net calls some seeds objects, not all
    for key in ("grasp_score_pred", "grasp_angle_cls_pred", "grasp_width_pred", "grasp_tolerance_pred"):
        torch.testing.assert_close(part[key][0][:, obj], full[key][0][:, obj])
        assert torch.count_nonzero(part[key][0][:, ~obj]) == 0
