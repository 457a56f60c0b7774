"""``tz detect`` on the cgn_pytorch package's example scenes, on a .ply written by open3d, and on bad files."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from tracking_zoo.cli import main
from tracking_zoo.eval.recording import entity_paths
from tracking_zoo.geometry import invert_pose, transform_points
from tracking_zoo.grasps import GraspGroup

OPENGL_TO_OPENCV = np.diag([1.0, -1.0, -1.0, 1.0])


def example_scenes() -> list[Path]:
    """The example scenes shipped in the cgn_pytorch package."""
    spec = importlib.util.find_spec("cgn_pytorch")
    if spec is None:
        return []
    return sorted((Path(spec.origin).parent / "scenes").glob("*.npz"))


def camera_frame_scene(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """A package scene as the camera saw it: points (N, 3) in its OpenCV camera frame and the
    world-from-camera pose (the scenes hold world points, table at z = 0, and an OpenGL camera pose)."""
    with np.load(path, allow_pickle=True) as z:
        world, pose_gl = z["arr_0"][0].astype(np.float64), z["arr_4"]
    pose = pose_gl @ OPENGL_TO_OPENCV
    return transform_points(invert_pose(pose), world).astype(np.float32), pose


def run_tz(capsys, *argv) -> tuple[int, str, str]:
    rc = main(["-q", *argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def check_folder(folder: Path, detector: str = "antipodal") -> GraspGroup:
    """The files of a tz detect folder; returns its grasps."""
    raw = np.load(folder / "grasps.npy", allow_pickle=False)
    assert raw.dtype == np.float64 and raw.ndim == 2 and raw.shape[1] == 17
    buf = folder / "resaved.npy"
    np.save(buf, raw)  # graspnetAPI's GraspGroup.save_npy is np.save of this array
    assert buf.read_bytes() == (folder / "grasps.npy").read_bytes()
    grasps = GraspGroup.from_npy(folder / "grasps.npy")
    assert len(grasps) > 0 and np.all(np.diff(grasps.scores) <= 0)
    import matplotlib.image

    assert matplotlib.image.imread(folder / "grasps.png").ndim == 3
    assert {"/live/cloud", "/live/detections"} <= set(entity_paths(folder / "recording.rrd"))
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["grasps"] == len(grasps) and summary["detector"]["name"] == detector
    return grasps


@pytest.mark.slow
@pytest.mark.skipif(not example_scenes(), reason="cgn_pytorch is not installed")
def test_example_scenes(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    for scene in example_scenes():
        pts, pose = camera_frame_scene(scene)
        np.savez(tmp_path / scene.name, xyz=pts)  # a bare camera-frame cloud: the camera pose is fitted
        rc, out, err = run_tz(capsys, "detect", str(tmp_path / scene.name), "detector.num_grasps=256")
        assert rc == 0, err
        folder = Path(out.strip().splitlines()[-1])
        assert folder.parent == tmp_path / "runs" / "detect"
        grasps = check_folder(folder)
        assert json.loads((folder / "summary.json").read_text())["camera_pose"] == "estimated"
        # grasps are on the objects: above the table in the scene's own world frame
        centres = transform_points(pose, grasps.translations[:50])
        assert np.median(centres[:, 2]) > 0.01, scene.name


@pytest.mark.slow
@pytest.mark.skipif(not example_scenes(), reason="cgn_pytorch is not installed")
def test_contact_graspnet_on_an_example_scene(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    scene = example_scenes()[0]
    pts, pose = camera_frame_scene(scene)
    np.savez(tmp_path / "scene.npz", xyz=pts, camera_pose=pose)  # the camera's pose comes with the cloud
    rc, out, err = run_tz(capsys, "detect", str(tmp_path / "scene.npz"), "detector.name=contact_graspnet",
                          "detector.num_grasps=128")
    assert rc == 0, err
    folder = Path(out.strip().splitlines()[-1])
    grasps = check_folder(folder, "contact_graspnet")
    assert json.loads((folder / "summary.json").read_text())["camera_pose"] == "file"
    centres = transform_points(pose, grasps.translations[:50])
    assert np.median(centres[:, 2]) > 0.01  # on the objects, not the table


def test_ply_written_by_open3d(tmp_path, monkeypatch, capsys):
    import open3d as o3d

    monkeypatch.chdir(tmp_path)
    rng = np.random.default_rng(0)
    table = np.c_[rng.uniform(-0.25, 0.25, (3000, 2)), np.zeros(3000)]
    box = np.concatenate([np.c_[rng.uniform(-0.02, 0.02, (500, 2)), np.full(500, 0.07)],
                          np.c_[np.full(250, -0.02), rng.uniform(-0.02, 0.02, 250), rng.uniform(0, 0.07, 250)],
                          np.c_[np.full(250, 0.02), rng.uniform(-0.02, 0.02, 250), rng.uniform(0, 0.07, 250)]])
    from tracking_zoo.objects.render import look_at

    cam = look_at(np.array([0.0, -0.4, 0.5]), np.zeros(3))
    pts = transform_points(invert_pose(cam), np.concatenate([table, box]))
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    pcd.colors = o3d.utility.Vector3dVector(np.where(np.arange(len(pts))[:, None] < 3000, 0.8, 0.2) * np.ones(3))
    o3d.io.write_point_cloud(str(tmp_path / "scene.ply"), pcd)
    rc, out, err = run_tz(capsys, "detect", str(tmp_path / "scene.ply"), "detector.num_grasps=64", "picture_grasps=5")
    assert rc == 0, err
    grasps = check_folder(Path(out.strip().splitlines()[-1]))
    centres = transform_points(cam, grasps.translations)
    assert np.all(np.abs(centres[:10, :2]) < 0.05)  # the best grasps are on the box, not the table


def test_any_registered_detector(tmp_path, monkeypatch, capsys, register_plugin):
    from fakes import FakeDetector, make_plugin_module

    register_plugin(make_plugin_module("tests-detect-fakes", register_detectors=[FakeDetector]))
    monkeypatch.chdir(tmp_path)
    np.save(tmp_path / "c.npy", np.random.default_rng(0).uniform(-0.1, 0.1, (200, 3)) + [0, 0, 0.5])
    rc, out, err = run_tz(capsys, "detect", str(tmp_path / "c.npy"), "detector.name=fake_detector", "detector.num_grasps=3")
    assert rc == 0, err
    grasps = check_folder(Path(out.strip().splitlines()[-1]), "fake_detector")
    expected = FakeDetector(FakeDetector.Config(num_grasps=3)).detect(None).grasps
    np.testing.assert_array_equal(grasps.array, expected.array)


@pytest.mark.parametrize("name, data, message", [
    ("missing.npz", None, "no such cloud file"),
    ("empty.npy", np.zeros((0, 3)), "empty"),
    ("nan.npy", np.full((50, 3), np.nan), "NaN or inf"),
    ("shape.npy", np.zeros((50, 2)), "expected an array of shape (N, 3)"),
    ("mm.npy", np.random.default_rng(0).uniform(0, 800, (50, 3)), "millimetres"),
    ("cloud.txt", "1 2 3", "unknown cloud format"),
])
def test_bad_files_exit_2_without_a_folder(tmp_path, monkeypatch, capsys, name, data, message):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / name
    if isinstance(data, np.ndarray):
        np.save(path, data)
    elif data is not None:
        path.write_text(data)
    rc, out, err = run_tz(capsys, "detect", str(path))
    assert rc == 2 and message in err and name in err and "Traceback" not in err
    assert not (tmp_path / "runs").exists()


def test_bad_option(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    np.save(tmp_path / "c.npy", np.zeros((10, 3)))
    rc, _, err = run_tz(capsys, "detect", str(tmp_path / "c.npy"), "detector.num_grasp=5")
    assert rc == 2 and "Did you mean 'detector.num_grasps'" in err


@pytest.fixture
def scored(register_plugin):
    from fakes import ScoredDetector, make_plugin_module

    register_plugin(make_plugin_module("tests-detect-scored", register_detectors=[ScoredDetector]))


def _png_shape(path: Path) -> tuple[int, int]:
    import matplotlib.image

    return matplotlib.image.imread(path).shape[:2]


def _organised(width=64, height=48, f=60.0) -> np.ndarray:
    """(H, W, 3) points of a pinhole camera (fx = fy = f, principal point at the image centre) looking at
    a tilted plane, with a hole (no depth) in one corner."""
    v, u = np.mgrid[0:height, 0:width].astype(np.float64)
    z = 0.6 + 0.002 * v
    grid = np.stack([(u - width / 2) * z / f, (v - height / 2) * z / f, z], axis=-1)
    grid[:5, :5] = np.nan
    return grid


def test_kept_grasps_are_printed_and_the_cloud_own_camera_draws_the_picture(tmp_path, monkeypatch, capsys, scored):
    monkeypatch.chdir(tmp_path)
    np.save(tmp_path / "organised.npy", _organised())
    rc, out, err = main(["detect", str(tmp_path / "organised.npy"), "detector.name=scored_detector",
                         "detector.min_score=0.5"]), *capsys.readouterr()
    assert rc == 0, err
    assert "6 grasps" in err and "kept 3 scoring at least detector.min_score = 0.5" in err
    folder = Path(out.strip().splitlines()[-1])
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["detected"] == 6 and summary["grasps"] == 3 and summary["intrinsics"] == "estimated"
    assert len(GraspGroup.from_npy(folder / "grasps.npy")) == 3
    h, w = _png_shape(folder / "grasps.png")
    assert abs(w / h - 64 / 48) < 0.03  # the camera's 4:3 image, not the 16:9 stand-in


def test_intrinsics_option(tmp_path, monkeypatch, capsys, scored):
    monkeypatch.chdir(tmp_path)
    flat = _organised().reshape(-1, 3)
    np.save(tmp_path / "flat.npy", flat[np.isfinite(flat).all(axis=1)])  # unorganised: no intrinsics of its own
    rc, out, err = run_tz(capsys, "detect", str(tmp_path / "flat.npy"), "detector.name=scored_detector",
                          "--intrinsics", "60,60,32,24,64,64")
    assert rc == 0, err
    folder = Path(out.strip().splitlines()[-1])
    assert json.loads((folder / "summary.json").read_text())["intrinsics"] == "option"
    h, w = _png_shape(folder / "grasps.png")
    assert abs(w / h - 1.0) < 0.03
    rc, _, err = run_tz(capsys, "detect", str(tmp_path / "flat.npy"), "--intrinsics", "60,60")
    assert rc == 2 and "--intrinsics" in err and "4 or 6 numbers" in err
