"""The contact_graspnet detector on the package's example scene with the shipped weights."""

from __future__ import annotations

import numpy as np
import pytest

import tracking_zoo as tz
from tracking_zoo import registry
from tracking_zoo.conventions import PANDA_MAX_WIDTH
from tracking_zoo.errors import ConfigError, InputError
from tracking_zoo.geometry import invert_pose, make_pose
from tracking_zoo.testing.scene import INTRINSICS
from tz_contact_graspnet import Config, ContactGraspNetDetector
from tz_contact_graspnet.convert import from_graspnet
from tz_contact_graspnet.weights import package_dir


def _camera_pose() -> np.ndarray:
    """World-from-camera (OpenCV axes) of a camera 0.7 m above the table, 0.5 m back, looking at the origin."""
    eye, target = np.array([0.0, -0.5, 0.7]), np.zeros(3)
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return make_pose(np.stack([x, np.cross(z, x), z], axis=1), eye)


@pytest.fixture(scope="module")
def scene():
    """The package's example scene 002330 (table frame, table at z = 0) as a camera-frame Frame."""
    world = np.load(package_dir() / "scenes" / "002330.npz")["arr_0"][0].astype(np.float64)
    T = _camera_pose()
    cam = world @ invert_pose(T)[:3, :3].T + invert_pose(T)[:3, 3]
    return world, tz.Frame(cam, np.full_like(cam, 0.5), 0.0, INTRINSICS, T)


@pytest.fixture(scope="module")
def detections(scene):
    _, frame = scene
    return {mode: ContactGraspNetDetector(Config(num_grasps=512, table_frame=mode, device="cpu")).detect(frame)
            for mode in ("camera_pose", "fit")}


def test_registered_under_its_name():
    assert registry.get("detector", "contact_graspnet") is ContactGraspNetDetector


@pytest.mark.parametrize("mode", ["camera_pose", "fit"])
def test_grasps_features_and_order(detections, mode):
    d = detections[mode]
    g = d.grasps
    assert len(g) == 512 and np.all(np.diff(g.scores) <= 0)
    assert d.seed_features.shape == (512, 128) and d.seed_features.dtype == np.float32
    assert d.global_feature.shape == (128,) and np.all(np.isfinite(d.seed_features))
    # the global feature is the max over all samples, so at least each grasp's own feature
    assert np.all(d.global_feature >= d.seed_features.max(0))
    assert np.all((g.widths > 0) & (g.widths <= 0.08))


@pytest.mark.parametrize("mode", ["camera_pose", "fit"])
def test_confident_grasps_are_on_the_objects(scene, detections, mode):
    world, frame = scene
    g = detections[mode].grasps
    centres = g.translations @ frame.camera_pose[:3, :3].T + frame.camera_pose[:3, 3]
    good = g.scores > 0.5
    assert good.sum() >= 50  # the package's own run finds about 130 above 0.5 on this scene
    assert np.mean(centres[good, 2] > 0.01) > 0.9  # on objects, not on the bare table (z = 0)


def test_contacts_are_cloud_points_in_the_camera_frame(scene, detections):
    world, _ = scene
    g = detections["camera_pose"].grasps
    g = g[g.widths < PANDA_MAX_WIDTH - 1e-9]  # the opening is capped: beyond, the contact cannot be recovered
    assert len(g) > 100
    contacts = from_graspnet(g, Config().width_margin).contacts
    cam = _camera_pose()
    back = contacts @ cam[:3, :3].T + cam[:3, 3]
    from scipy.spatial import cKDTree

    dist, _ = cKDTree(world).query(back)
    assert dist.max() < 1e-5  # every grasp's contact is a sampled point of the cloud, moved back exactly


def test_bad_options_and_input():
    with pytest.raises(ConfigError, match="num_grasps"):
        ContactGraspNetDetector(Config(num_grasps=4096))
    with pytest.raises(ConfigError, match="table_frame"):
        ContactGraspNetDetector(Config(table_frame="world"))
    with pytest.raises(ConfigError, match="width_margin"):
        ContactGraspNetDetector(Config(width_margin=0.5))
    with pytest.raises(ConfigError, match="detector.device"):
        ContactGraspNetDetector(Config(device="tpu"))
    det = ContactGraspNetDetector(Config(num_grasps=8, device="cpu"))
    few = np.random.default_rng(0).uniform(-0.1, 0.1, (100, 3)) + [0, 0, 0.6]
    with pytest.raises(InputError, match="num_samples"):
        det.detect(tz.Frame(few, np.full_like(few, 0.5), 0.0, INTRINSICS, np.eye(4)))
