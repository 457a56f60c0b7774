"""Reading a user's cloud files: every format, the fields they may carry, and each bad file."""

from __future__ import annotations

import numpy as np
import pytest

from tracking_zoo.errors import DataError
from tracking_zoo.frames import NO_COLOUR, Frame
from tracking_zoo.live.clouds import make_cloud, read_cloud, save_frame, to_frame


def _points(n=500, seed=0):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-0.2, 0.2, (n, 3)) + [0.0, 0.0, 0.8]).astype(np.float32)


def test_npz_with_every_field(tmp_path):
    pts = _points()
    rgb = np.random.default_rng(1).integers(0, 256, pts.shape, dtype=np.uint8)
    pose = np.eye(4)
    pose[:3, 3] = [0.1, 0.2, 0.9]
    K = np.array([[500.0, 0, 320], [0, 500, 180], [0, 0, 1]])
    np.savez(tmp_path / "c.npz", xyz=pts, rgb=rgb, camera_pose=pose, intrinsics=K, image_size=[640, 360], timestamp=2.5)
    c = read_cloud(tmp_path / "c.npz")
    np.testing.assert_array_equal(c.points, pts)
    np.testing.assert_allclose(c.colors, rgb / 255.0, atol=1e-7)
    np.testing.assert_array_equal(c.camera_pose, pose)
    np.testing.assert_array_equal(c.intrinsics, K)
    assert c.image_size == (640, 360) and c.timestamp == 2.5
    f = to_frame(c, index=3)
    assert f.index == 3 and f.timestamp == 2.5 and to_frame(c, 3, timestamp=7.0).timestamp == 7.0


def test_npy_xyz_and_xyzrgb(tmp_path):
    pts = _points()
    np.save(tmp_path / "a.npy", pts)
    np.save(tmp_path / "b.npy", np.concatenate([pts, np.full(pts.shape, 0.25, np.float32)], 1))
    a, b = read_cloud(tmp_path / "a.npy"), read_cloud(tmp_path / "b.npy")
    np.testing.assert_array_equal(a.points, pts)
    assert a.colors is None and np.all(b.colors == 0.25)
    assert np.all(to_frame(a).colors == NO_COLOUR)


@pytest.mark.parametrize("ext", [".ply", ".pcd"])
def test_open3d_files_with_colours(tmp_path, ext):
    import open3d as o3d

    pts = _points()
    rgb = np.random.default_rng(2).uniform(0, 1, pts.shape)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts.astype(np.float64)))
    pcd.colors = o3d.utility.Vector3dVector(rgb)
    assert o3d.io.write_point_cloud(str(tmp_path / f"c{ext}"), pcd)
    c = read_cloud(tmp_path / f"c{ext}")
    np.testing.assert_allclose(c.points, pts, atol=1e-6)
    np.testing.assert_allclose(c.colors, rgb, atol=1 / 255)


def test_saved_frame_reads_back_bit_for_bit(tmp_path):
    pose = np.eye(4)
    pose[:3, 3] = [0.0, -0.3, 0.6]
    K = np.array([[300.0, 0, 80], [0, 300, 45], [0, 0, 1]])
    pts = _points()
    f = Frame(pts, np.random.default_rng(3).uniform(0, 1, pts.shape), 0.1 * 3, K, pose, (160, 90), 3)
    g = to_frame(read_cloud(save_frame(tmp_path / "f.npz", f)), index=3)
    for name in ("points", "colors", "camera_pose", "intrinsics"):
        np.testing.assert_array_equal(getattr(g, name), getattr(f, name))
    assert (g.timestamp, g.image_size, g.index) == (f.timestamp, f.image_size, f.index)


def _write(path, arr):
    np.save(path, arr)
    return path


@pytest.mark.parametrize("make, message", [
    (lambda p: p / "missing.npy", "no such cloud file"),
    (lambda p: (p / "c.xyz").write_text("0 0 0\n") and p / "c.xyz", "unknown cloud format '.xyz'"),
    (lambda p: _write(p / "empty.npy", np.zeros((0, 3))), "empty"),
    (lambda p: _write(p / "nan.npy", np.where(np.arange(300)[:, None] == 5, np.nan, _points(300))), "1 of 300 points are NaN or inf"),
    (lambda p: _write(p / "inf.npy", np.where(np.arange(300)[:, None] == 7, np.inf, _points(300))), "NaN or inf"),
    (lambda p: _write(p / "four.npy", np.zeros((10, 4))), "shape (N, 3)"),
    (lambda p: _write(p / "stack.npy", np.zeros((2, 10, 3))), "organised (2, 10, 3) cloud has depth"),
    (lambda p: _write(p / "mm.npy", _points() * 1000), "millimetres"),
    (lambda p: _write(p / "text.npy", np.array([["a", "b", "c"]])), "must be numbers"),
])
def test_bad_files_are_clear_errors(tmp_path, make, message):
    path = make(tmp_path)
    with pytest.raises(DataError) as exc:
        read_cloud(path)
    assert message in str(exc.value) and path.name in str(exc.value)


def test_bad_npz_contents(tmp_path):
    np.savez(tmp_path / "two.npz", a=_points(), b=_points())
    with pytest.raises(DataError, match="no 'xyz'.*a, b"):
        read_cloud(tmp_path / "two.npz")
    np.savez(tmp_path / "rgb.npz", xyz=_points(), rgb=np.full((500, 3), 2.0))
    with pytest.raises(DataError, match=r"float colours must be finite and lie in \[0, 1\]"):
        read_cloud(tmp_path / "rgb.npz")
    np.savez(tmp_path / "pose.npz", xyz=_points(), camera_pose=np.ones((4, 4)))
    with pytest.raises(DataError, match="camera_pose"):
        read_cloud(tmp_path / "pose.npz")
    (tmp_path / "junk.ply").write_text("not a ply file")
    with pytest.raises(DataError, match="no points"):
        read_cloud(tmp_path / "junk.ply")


def test_nonfinite_rows_dropped_on_request_and_extent_limit_is_an_option():
    pts = _points(100).astype(np.float64)
    pts[[3, 50]] = np.nan
    rgb = np.full((100, 3), 0.5)
    c = make_cloud(pts, rgb, drop_nonfinite=True)
    assert len(c.points) == 98 and len(c.colors) == 98 and np.all(np.isfinite(c.points))
    wide = _points(100) * 30
    with pytest.raises(DataError, match="spans .* more than 10 m"):
        make_cloud(wide)
    assert len(make_cloud(wide, max_extent=50).points) == 100


def test_organised_cloud_gives_its_intrinsics_and_drops_its_holes(tmp_path):
    from tracking_zoo.live.clouds import estimate_intrinsics

    w, h, f = 40, 30, 50.0
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    z = 0.5 + 0.001 * u
    grid = np.stack([(u - 19.5) * z / f, (v - 14.5) * z / 45.0, z], axis=-1)
    grid[0, :] = 0.0  # no depth
    grid[1, :3] = np.nan
    np.testing.assert_allclose(estimate_intrinsics(grid), [[f, 0, 19.5], [0, 45.0, 14.5], [0, 0, 1]], atol=1e-9)
    np.save(tmp_path / "o.npy", grid)
    cloud = read_cloud(tmp_path / "o.npy")
    assert cloud.intrinsics_source == "estimated" and cloud.image_size == (w, h)
    assert len(cloud.points) == w * h - w - 3
    assert estimate_intrinsics(np.random.default_rng(0).uniform(0.1, 1, (30, 40, 3))) is None  # not a pinhole grid
