import numpy as np
import pytest

from tracking_zoo import Frame, Symmetry
from tracking_zoo.errors import InputError

K = np.array([[500.0, 0, 320], [0, 500, 180], [0, 0, 1]])


def frame(points):
    return Frame(points=points, colors=np.zeros_like(points), timestamp=0.0, intrinsics=K, camera_pose=np.eye(4))


def test_frame_rejects_empty_and_nan_clouds():
    with pytest.raises(InputError, match="empty"):
        frame(np.zeros((0, 3)))
    pts = np.ones((5, 3))
    pts[2, 1] = np.nan
    with pytest.raises(InputError, match="NaN"):
        frame(pts)


def test_frame_is_read_only_float32():
    f = frame(np.ones((4, 3)))
    assert f.points.dtype == np.float32
    with pytest.raises(ValueError):
        f.points[0, 0] = 2.0


def test_frame_rejects_bad_camera_pose():
    pose = np.eye(4)
    pose[:3, :3] *= 2.0
    with pytest.raises(InputError, match="orthonormal"):
        Frame(points=np.ones((4, 3)), colors=np.zeros((4, 3)), timestamp=0.0, intrinsics=K, camera_pose=pose)


def test_revolution_symmetry_group_keeps_axis_points_fixed():
    sym = Symmetry("revolution", axis=np.array([0.0, 0.0, 1.0]), origin=np.array([0.1, 0.0, 0.0]))
    group = sym.group(8)
    assert group.shape == (8, 4, 4)
    p = np.array([0.1, 0.0, 0.5, 1.0])
    np.testing.assert_allclose(group @ p, np.tile(p, (8, 1)), atol=1e-12)
    assert Symmetry.from_dict(sym.to_dict()).kind == "revolution"
