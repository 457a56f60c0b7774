"""backend=onnx against backend=torch on the package's example scene 002330, with the shipped weights.

Tolerance (float32, the two runtimes add in other orders): grasp scores within 1e-4, approach and
baseline axes within 0.5 deg (the worst of 2048 samples is about 0.3 deg; test_reference.py allows
1 deg against the package), hand-pose translations within 0.1 mm, widths within 0.1 mm, point
features within 1e-3 of their largest magnitude; the best 512 are the same samples but for swaps
among near-equal scores.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

pytest.importorskip("onnxruntime")

from tz_contact_graspnet import Config  # noqa: E402
from tz_contact_graspnet.detector import ContactGraspNetRuntime  # noqa: E402
from tz_contact_graspnet.onnx_backend import graph_path  # noqa: E402
from tz_contact_graspnet.weights import WEIGHTS_SHA256, package_dir  # noqa: E402

import tracking_zoo as tz  # noqa: E402
from tracking_zoo.errors import ConfigError  # noqa: E402
from tracking_zoo.testing.scene import INTRINSICS  # noqa: E402


def _deg(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    cos = (u * v).sum(1) / np.linalg.norm(u, axis=1) / np.linalg.norm(v, axis=1)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


@pytest.fixture(scope="module")
def cloud() -> np.ndarray:
    """Scene 002330 in its table frame, (20000, 3) float32."""
    return np.load(package_dir() / "scenes" / "002330.npz")["arr_0"][0].astype(np.float32)


@pytest.fixture(scope="module")
def data_root(tmp_path_factory):
    """One private TRACKING_ZOO_DATA for the module (the graph is exported once into it)."""
    root = tmp_path_factory.mktemp("tz-data")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TRACKING_ZOO_DATA", str(root))
        yield root


@pytest.fixture(scope="module")
def runtimes(data_root):
    return {b: ContactGraspNetRuntime(Config(num_grasps=512, device="cpu", backend=b, table_frame="camera_pose"))
            for b in ("torch", "onnx")}


def test_the_graph_is_exported_once_under_the_data_root_keyed_by_the_weights(runtimes, data_root):
    path = graph_path(WEIGHTS_SHA256)
    assert path.is_file() and data_root in path.parents and WEIGHTS_SHA256[:16] in path.name
    stamp = path.stat().st_mtime_ns
    ContactGraspNetRuntime(Config(device="cpu", backend="onnx"))
    assert path.stat().st_mtime_ns == stamp  # reused, not exported again


def test_onnx_outputs_equal_torch_within_tolerance(runtimes, cloud):
    a, b = (runtimes[k].forward(cloud) for k in ("torch", "onnx"))
    assert torch.equal(a.sample, b.sample) and torch.equal(a.points, b.points)  # the same samples
    sa, sb = torch.sigmoid(a.logits).numpy(), torch.sigmoid(b.logits).numpy()
    assert np.abs(sa - sb).max() < 1e-4
    assert _deg(a.approach.numpy(), b.approach.numpy()).max() < 0.5
    assert _deg(a.baseline.numpy(), b.baseline.numpy()).max() < 0.5
    assert np.abs(a.width.numpy() - b.width.numpy()).max() < 1e-4
    fa, fb = a.features.numpy(), b.features.numpy()
    assert np.abs(fa - fb).max() < 1e-3 * np.abs(fa).max()


def test_onnx_detections_equal_torch_within_tolerance(runtimes, cloud):
    from scipy.spatial import cKDTree

    frame = tz.Frame(cloud.astype(np.float64), np.full_like(cloud, 0.5), 0.0, INTRINSICS, np.eye(4))
    ga, gb = (runtimes[k].detect(frame).grasps for k in ("torch", "onnx"))
    assert len(ga) == len(gb) == 512
    assert np.abs(ga.scores - gb.scores).max() < 1e-4  # both sorted best first
    # the same grasps, but for swaps among near-equal scores at the cut (nearest hand pose within 0.1 mm)
    dist, j = cKDTree(gb.translations).query(ga.translations)
    same = dist < 1e-4
    assert same.mean() >= 0.99
    cos = np.einsum("nij,nij->n", ga.rotation_matrices[same], gb.rotation_matrices[j[same]])
    assert np.degrees(np.arccos(np.clip((cos - 1) / 2, -1, 1))).max() < 0.5
    assert np.abs(ga.widths[same] - gb.widths[j[same]]).max() < 1e-4


def test_an_unknown_backend_is_refused():
    with pytest.raises(ConfigError, match="detector.backend"):
        ContactGraspNetRuntime(Config(backend="tensorrt"))
