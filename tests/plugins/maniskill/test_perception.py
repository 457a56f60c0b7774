"""Real simulation and rendering: the wrist camera's cloud, whole and cropped around the target, and
which grasps hold an object between their fingers."""

from contextlib import contextmanager

import numpy as np
import pytest

pytest.importorskip("mani_skill")


@contextmanager
def ready_view():
    """Two 5 cm cubes 25 cm apart on the still tray, the arm at its ready pose: (the unwrapped env,
    the executor's Config (the crop at 12 cm), its Perception, the ready camera pose (4, 4), the
    cubes' positions (2, 3))."""
    from tz_maniskill import ManiSkillExecutor, assets
    from tz_maniskill.arm import Arm
    from tz_maniskill.motion import sample_motion
    from tz_maniskill.observation import camera_pose_cv
    from tz_maniskill.perception import Perception
    from tz_maniskill.reach import Reach
    from tz_maniskill.recording import EpisodeRecorder
    from tz_maniskill.runner import make_env
    from tz_maniskill.stats import EpisodeStats

    # a crop narrower than the cubes' spacing (they lie 16 cm apart in x and 19 cm in y)
    cfg = ManiSkillExecutor.Config(motion="physics", crop_m=0.12)
    spec = dict(assets.prepare(assets.primitive_models()[2]).__dict__)
    env = make_env(cfg, [dict(spec, name="cube#0"), dict(spec, name="cube#1")])
    try:
        still = sample_motion(np.random.default_rng(0), (0.0, 0.0), 0.0, 0.0, 0.0)
        env.reset(seed=0, options=dict(motion=still.to_dict(), offsets=[[-0.1, 0.0, 0.0], [0.15, 0.0, 0.0]]))
        u = env.unwrapped
        arm = Arm(u, cfg)
        assert arm.go_ready() is not None
        eyes = Perception(u, cfg, None, None, Reach(cfg, arm, float(u.support_top())), EpisodeStats(),
                          np.random.default_rng(0), EpisodeRecorder(None, "test", 5), {})
        yield u, cfg, eyes, camera_pose_cv(u.observe()), u.object_poses()[:, :3, 3]
    finally:
        env.close()


@pytest.mark.slow
def test_the_follow_cloud_keeps_the_target_and_the_support_around_it_and_drops_the_rest(data_root):
    with ready_view() as (u, cfg, eyes, ready_cam, cubes):
        ids = u.object_seg_ids()
        whole = eyes.observe(ready_cam)
        crop = eyes.observe(ready_cam, around=cubes[0])
        assert whole is not None and crop is not None
        on = [[int(np.sum(ob.point_seg == i)) for i in ids] for ob in (whole, crop)]
        assert on[0][0] > 50 and on[0][1] > 50, on  # the camera at the ready pose sees both cubes
        # only the workspace within crop_m (x and y) of the target is left: its cube and the tray
        # around it; the cube 25 cm away is gone
        assert np.abs(crop.world_points[:, :2] - cubes[0, :2]).max() <= cfg.crop_m + 1e-6
        assert on[1][1] == 0 and on[1][0] >= 0.5 * on[0][0], on
        tray = np.abs(crop.world_points[:, 2] - u.support_top()) < 0.003
        assert tray.mean() > 0.5  # the support's plane still dominates the cropped cloud
        assert len(crop.frame.points) < len(whole.frame.points)


@pytest.mark.slow
def test_only_grasps_with_an_object_between_their_fingers_can_be_targets(data_root):
    from tracking_zoo.geometry import invert_pose, make_pose
    from tracking_zoo.grasps import GraspGroup

    with ready_view() as (u, cfg, eyes, ready_cam, cubes):
        ob = eyes.observe(ready_cam)
        R = np.stack([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]], axis=1)  # approach down, close along x
        centres = [cubes[0] + [0.0, 0.0, 0.035], cubes[1] + [0.0, 0.0, 0.035],
                   np.array([0.0, 0.15, u.support_top() + 0.045])]  # the two cubes, the bare tray
        poses = np.stack([invert_pose(ready_cam) @ make_pose(R, c) for c in centres])
        grasps = GraspGroup.from_parts(poses[:, :3, :3], poses[:, :3, 3], widths=0.08, depths=0.03)
        assert eyes.on_objects(grasps, ob).tolist() == [True, True, False]
        # the bare tray's grasp scores best, yet the target is the best one on an object
        grasps = GraspGroup.from_parts(poses[:, :3, :3], poses[:, :3, 3], scores=np.array([0.5, 0.2, 0.9]),
                                       widths=0.08, depths=0.03)
        assert eyes.reach.choose(grasps, ready_cam, allowed=eyes.on_objects(grasps, ob)) == 0
        assert eyes.reach.choose(grasps, ready_cam) == 2
