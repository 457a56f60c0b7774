"""Scoring arbitrary grasps against meshes, and scene-level labels."""

from __future__ import annotations

import numpy as np
import pytest

from tracking_zoo.geometry import invert_pose
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.objects.annotation import AnnotationSettings, compute_annotation
from tracking_zoo.objects.grasp_quality import evaluate_grasps, grasp_quality
from tracking_zoo.objects.scene_labels import SceneObject, scene_grasps

from .scenes import table_scene

DOWN = np.stack([[0, 0, -1.0], [1.0, 0, 0], [0, -1.0, 0]], axis=1)  # approach -z, close along x


@pytest.fixture(scope="module")
def scene():
    return table_scene()


def _world_grasps(R, t, widths, depths, cam):
    """Grasps given in the world frame, returned in the camera frame."""
    g = GraspGroup.from_parts(np.broadcast_to(R, (len(t), 3, 3)), t, widths=widths, depths=depths)
    return g.transform(invert_pose(cam))


def test_hand_made_grasps_on_the_box(scene):
    objs, poses, cam, cam_poses, _, _ = scene
    infos = {1: objs[0].info(), 2: objs[1].info()}
    box_pose = poses[0]
    top = box_pose[:3, 3] + [0, 0, 0.03]
    R = box_pose[:3, :3] @ DOWN  # closing along the box's x axis (4 cm)
    t = np.stack([
        top,                                              # around the box: good
        top + box_pose[:3, :3] @ [0.02, 0, 0],            # moved along the closing axis: a finger in the box
        top + [0, 0, 0.3],                                # in the air: empty
        top - [0, 0, 0.005],                              # fingertips into the table
    ])
    g = _world_grasps(R, t, [0.05, 0.05, 0.05, 0.05], [0.02, 0.02, 0.02, 0.04], cam)
    q = grasp_quality(g, infos, cam_poses, cam)
    assert q.scores[0] == pytest.approx(0.2)
    assert q.object_ids[0] == 1
    assert q.scores[1] == -1 and q.collision[1]
    assert q.scores[2] == -1 and q.empty[2]
    assert q.scores[3] == -1 and q.collision[3]
    assert np.array_equal(evaluate_grasps(g, infos, cam_poses, cam), q.scores)
    # without the table the deep grasp would hold
    assert grasp_quality(g[3], infos, cam_poses, None).scores[0] == pytest.approx(0.2)


def test_too_narrow_opening_fails(scene):
    objs, poses, cam, cam_poses, _, _ = scene
    top = poses[0][:3, 3] + [0, 0, 0.03]
    g = _world_grasps(poses[0][:3, :3] @ DOWN, top[None], [0.03], [0.02], cam)
    assert evaluate_grasps(g, {1: objs[0].info()}, {1: cam_poses[1]}, cam)[0] == -1


def test_empty_inputs(scene):
    objs, _, cam, cam_poses, _, _ = scene
    assert evaluate_grasps(GraspGroup.empty(), {1: objs[0].info()}, cam_poses, cam).shape == (0,)
    g = _world_grasps(DOWN, np.zeros((1, 3)), [0.05], [0.02], cam)
    assert evaluate_grasps(g, {}, {}, cam).tolist() == [-1.0]


def test_scene_labels_filter_other_objects_table_and_visibility(scene):
    objs, poses, cam, cam_poses, pts, ids = scene
    settings = AnnotationSettings(num_points=24, num_views=24, num_angles=6)
    sobjs = [SceneObject(i + 1, o, compute_annotation(o, settings), cam_poses[i + 1]) for i, o in enumerate(objs)]
    g = scene_grasps(sobjs, cam)
    assert len(g) > 0 and set(np.unique(g.object_ids)) <= {1, 2}
    # the labels survive the evaluator: no collision with the other object or the table
    infos = {1: objs[0].info(), 2: objs[1].info()}
    sample = g[np.random.default_rng(0).choice(len(g), size=min(300, len(g)), replace=False)]
    q = grasp_quality(sample, infos, cam_poses, cam)
    assert np.allclose(q.scores, 1.1 - sample.scores, atol=1e-6)
    # visibility: with only the box's points observed, no cylinder grasp remains
    seen = scene_grasps(sobjs, cam, cloud=pts[ids == 1])
    assert len(seen) > 0 and set(np.unique(seen.object_ids)) == {1}
    # objects pushed together: fewer labels survive
    close = table_scene(gap=0.055)
    sclose = [SceneObject(i + 1, o, s.annotation, close[3][i + 1]) for i, (o, s) in enumerate(zip(objs, sobjs))]
    assert len(scene_grasps(sclose, close[2])) < len(g)
