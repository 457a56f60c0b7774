"""What the antipodal detector promises: shapes, sorted scores, exactly M, errors, no valid grasps."""

from __future__ import annotations

import numpy as np
import pytest

import tracking_zoo as tz
from tracking_zoo import registry
from tracking_zoo.errors import ConfigError, InputError
from tracking_zoo.objects.grasp_quality import grasp_quality
from tz_antipodal import AntipodalDetector

from objects.scenes import K, table_scene


@pytest.fixture(scope="module")
def scene():
    return table_scene(num_points=8000)


def _det(**kw):
    return AntipodalDetector(AntipodalDetector.Config(**kw))


def test_registered_under_its_name():
    assert registry.get("detector", "antipodal") is AntipodalDetector


def test_promises_on_a_rendered_scene(scene):
    objs, _, cam, cam_poses, pts, _ = scene
    frame = tz.Frame(pts, np.full_like(pts, 0.5), 0.0, K, cam)
    det = _det(num_grasps=64)
    out = det.detect(frame)
    g = out.grasps
    assert isinstance(out, tz.Detections) and isinstance(g, tz.GraspGroup)
    assert len(g) == 64  # exactly M when enough valid grasps exist
    assert g.array.shape == (64, 17)
    assert np.all(np.diff(g.scores) <= 0)  # best first
    assert np.all((g.widths > 0) & (g.widths <= 0.1))
    assert np.allclose(g.heights, 0.02) and np.allclose(g.depths, 0.02)
    # the grasps sit on the objects and a good share of them hold on the true meshes
    q = grasp_quality(g, {1: objs[0].info(), 2: objs[1].info()}, cam_poses, cam)
    assert (q.scores > 0).mean() > 0.3
    # deterministic: open3d (the table RANSAC) runs on one thread, so the plane cannot change
    import open3d as o3d

    assert o3d.utility.get_max_threads() == 1
    assert np.array_equal(det.detect(frame).grasps.array, g.array)


def test_fewer_only_when_fewer_exist(scene):
    pts = scene[4]
    big = _det(num_grasps=100000).detect_points(pts)
    assert 0 < len(big) < 100000
    assert len(_det(num_grasps=len(big)).detect_points(pts)) == len(big)


def test_empty_and_bad_clouds_raise():
    det = _det()
    with pytest.raises(InputError, match="empty"):
        det.detect_points(np.zeros((0, 3)))
    with pytest.raises(InputError, match="NaN"):
        det.detect_points(np.array([[0.0, 0.0, np.nan]] * 10))
    with pytest.raises(InputError, match="shape"):
        det.detect_points(np.zeros((10, 2)))


def test_no_valid_grasps_gives_an_empty_group():
    rng = np.random.default_rng(0)
    plane = np.c_[rng.uniform(-0.3, 0.3, (5000, 2)), np.full(5000, 0.6)]  # a bare table seen from above
    g = _det().detect_points(plane)
    assert isinstance(g, tz.GraspGroup) and len(g) == 0
    assert len(_det().detect_points(np.array([[0.0, 0.0, 0.5]]))) == 0


def test_bad_config_is_a_config_error():
    with pytest.raises(ConfigError, match="num_grasps"):
        _det(num_grasps=0)
    with pytest.raises(ConfigError, match="detector.threads"):
        _det(threads=-1)


def test_side_on_normals_find_a_lying_capsule_seen_from_above():
    """The camera sees only the top of a lying capsule, whose normals lean towards it; the
    side-on test still pairs the two flanks and closes across the capsule's axis."""
    from tracking_zoo.geometry import invert_pose, make_pose
    from tracking_zoo.objects.library import make_procedural
    from tracking_zoo.objects.render import look_at, render_cloud

    from objects.scenes import SIZE

    capsule = make_procedural("capsule", {"r": 0.02, "length": 0.08}, "cap_s", texture_seed=3)  # axis along x
    lying = make_pose(np.eye(3), [0.0, 0.0, 0.02])
    cam = look_at(np.array([0.0, -0.05, 0.45]), np.array([0.0, 0.0, 0.0]))
    pts, _, _ = render_cloud([capsule], [lying], cam, K, size=SIZE, num_points=6000)
    plain = _det(num_grasps=100000, side_normals=False).detect_points(pts)
    side = _det(num_grasps=100000, side_normals=True).detect_points(pts)
    assert len(side) > 2 * len(plain)
    axis_cam = (invert_pose(cam) @ lying)[:3, :3] @ np.array([1.0, 0.0, 0.0])
    closing = side.rotation_matrices[:, :, 1]
    assert np.median(np.abs(closing @ axis_cam)) < 0.3  # closing across the axis, not along it
    assert np.all(side.widths <= 0.1)
