"""The plugin's network reproduces cgn-pytorch's own forward pass (stored in reference.npz).

reference.npz holds, for the package's three example scenes and one moving_synth frame (its cloud
stored in 0.1 mm steps, table frame, random order), the outputs of the package's ``CGN.forward``
run in float64 at the same 2048 farthest-point samples: scores (sigmoid), widths, the hand
poses' translations and their approach and baseline axes, and the point features of the first 32
samples (how to regenerate it: plugins/tz_contact_graspnet/README.md).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from tracking_zoo.conventions import PANDA_MAX_WIDTH
from tz_contact_graspnet.convert import from_network, hand_poses
from tz_contact_graspnet.model import farthest_points
from tz_contact_graspnet.weights import load, package_dir

REFERENCE = Path(__file__).with_name("reference.npz")
SCENES = ["002330", "004086", "005274", "moving_synth"]


@pytest.fixture(scope="module")
def net():
    return load().double()


def _cloud(ref, name: str) -> np.ndarray:
    if name == "moving_synth":
        return ref[f"{name}/cloud"].astype(np.float32) * np.float32(1e-4)
    return np.load(package_dir() / "scenes" / f"{name}.npz")["arr_0"][0].astype(np.float32)


def _deg(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    cos = (u * v).sum(1) / np.linalg.norm(u, axis=1) / np.linalg.norm(v, axis=1)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


@pytest.mark.parametrize("name", SCENES)
def test_forward_matches_the_package(net, name):
    ref = np.load(REFERENCE)
    pts = _cloud(ref, name)
    sample = ref[f"{name}/sample"].astype(np.int64)
    with torch.no_grad():
        out = net(torch.from_numpy(pts).double(), torch.from_numpy(sample))
    # the plugin's own farthest-point sampling picks the same points
    assert np.array_equal(farthest_points(torch.from_numpy(pts), len(sample)).numpy(), sample)
    np.testing.assert_allclose(out.points.numpy(), pts[sample], atol=1e-6)
    score = torch.sigmoid(out.logits).numpy()
    assert np.abs(score - ref[f"{name}/score"]).max() < 1e-3
    approach, baseline = out.approach.numpy(), out.baseline.numpy()
    assert _deg(approach, ref[f"{name}/approach"].astype(np.float64)).max() < 1.0
    assert _deg(baseline, ref[f"{name}/baseline"].astype(np.float64)).max() < 1.0
    raw = out.width.numpy()
    np.testing.assert_allclose(np.clip(raw, 0.0, PANDA_MAX_WIDTH), ref[f"{name}/width"], atol=1e-4)
    # the hand pose built from contact, axes and signed width is where the package puts it (within
    # 1 mm); it clamps widths to [-0.16, 0.08] m, the plugin to the Panda's 0.08 m either way
    T = hand_poses(from_network(out.points.numpy(), approach, baseline, raw, score))
    inside = raw >= -PANDA_MAX_WIDTH
    assert inside.mean() > 0.95 and (raw < 0).mean() > 0.2  # the signed widths are exercised
    assert np.abs(T[inside, :3, 3] - ref[f"{name}/translation"][inside]).max() < 1e-3
    feats = ref[f"{name}/features"]
    np.testing.assert_allclose(out.features.numpy()[: len(feats)], feats, rtol=1e-4, atol=1e-4 * np.abs(feats).max())
