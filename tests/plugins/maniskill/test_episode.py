"""Real simulation: the object drive, and one short closed-loop episode with rendering (CI)."""

import csv
import json

import numpy as np
import pytest
from omegaconf import OmegaConf

pytest.importorskip("mani_skill")

from tracking_zoo.config import validate  # noqa: E402
from tracking_zoo.experiment import execute  # noqa: E402
from tracking_zoo.runs import RunDir  # noqa: E402

REASONS = {"success", "no_grasps", "target_lost", "ik_failure", "out_of_reach", "out_of_view", "timeout",
           "grasp_failed", "wrong_object"}


@pytest.mark.slow
def test_one_real_episode_under_physics_lifts_the_object_10_cm(tmp_path, data_root, topdown_detector):
    cfg = validate(OmegaConf.create({
        "experiment": "executor_ci", "mode": "executor", "seed": 0,
        "detector": {"name": "topdown_test"}, "tracker": {"name": "nearest"},
        "executor": {"name": "maniskill", "episodes": 1, "scenes": "single", "episode_limit": 1, "objects": "seen",
                     "motion": "physics", "tick_mode": "fixed"},
    }), {})
    run = RunDir(tmp_path / "run")
    summary = execute(cfg, run)
    on_disk = json.loads((run.path / "summary.json").read_text())
    assert on_disk["episodes"] == 1 and on_disk["executor"]["name"] == "maniskill"
    assert on_disk["tracker"]["name"] == "nearest"
    assert set(on_disk["per_object"]) == {"box_00"}
    with open(run.path / "episodes.csv") as fh:
        (row,) = list(csv.DictReader(fh))
    assert row["reason"] in REASONS
    assert int(row["ticks"]) > 0 and float(row["detect_ms"]) > 0
    assert float(row["wall_s"]) < 90.0
    # Fixed tick: physics, rendering and the detector are seeded, so the outcome is reproducible;
    # this scene and seed are grasped off the moving tray and lifted 10 cm (gravity is on throughout).
    assert row["motion"] == "physics" and on_disk["executor"]["motion"] == "physics"
    assert summary["successes"] == 1, row
    assert float(row["lift_m"]) >= 0.10
    # The judge's account of the grasp: the box stayed put on the tray until the fingers closed on it,
    # and the hand closed within a pad's half span (1 cm) of the target grasp along the pads.
    assert float(row["slide_track_m"]) < 0.005 and float(row["slide_approach_m"]) < 0.005, row
    assert abs(float(row["grasp_err_side_m"])) < 0.01 and float(row["tilt_deg"]) < 5.0, row
    # The episode's picture strip: four wrist-camera panels side by side.
    import matplotlib.image

    strip = matplotlib.image.imread(run.path / "episodes" / "0.png")
    assert row["picture"] == "episodes/0.png" and strip.shape[1] > 3 * strip.shape[0]
    # The recording holds the camera image, the cloud, the tracked grasp and the TCP.
    from rerun.chunk import RrdReader

    reader = RrdReader(str(run.path / "recordings" / "episode_000.rrd"))
    paths = {c.entity_path for c in reader.stream(store=reader.recordings()[0])}
    assert {"/camera/rgb", "/world/cloud", "/world/tracked_grasp", "/world/tcp"} <= paths
    assert (run.path / "recording.rrd").is_file()


def one_episode(tmp_path, detector: str, tracker: str, **executor) -> dict:
    """episodes.csv's row of one fixed-tick episode (no recording, no pictures) on the first scene of
    ``executor["scenes"]`` (default: single)."""
    options = {"name": "maniskill", "episodes": 1, "scenes": "single", "episode_limit": 1, "objects": "seen",
               "tick_mode": "fixed", "record": False, "pictures": False, **executor}
    cfg = validate(OmegaConf.create({"experiment": "executor_test", "mode": "executor", "seed": 0,
                                     "detector": {"name": detector}, "tracker": {"name": tracker}, "executor": options}), {})
    run = RunDir(tmp_path / "run")
    execute(cfg, run)
    with open(run.path / "episodes.csv") as fh:
        (row,) = list(csv.DictReader(fh))
    return row


@pytest.mark.slow
@pytest.mark.parametrize("regrasp_after_s", [1.0, 0.0])
def test_a_target_out_of_reach_is_replaced_by_a_reachable_detection(tmp_path, data_root, topdown_detector,
                                                                     tilting_tracker, regrasp_after_s):
    row = one_episode(tmp_path, "topdown_test", "tilting_test", max_tracking_s=4.0, regrasp_after_s=regrasp_after_s)
    if regrasp_after_s > 0:
        # every tracked grasp is tipped out of reach, so the executor keeps taking reachable detections
        assert int(row["regrasps"]) >= 2 and row["reason"] != "out_of_reach", row
    else:
        assert int(row["regrasps"]) == 0 and row["reason"] == "out_of_reach", row


@pytest.mark.slow
def test_a_frame_whose_grasps_fail_validation_is_recorded_and_the_episode_goes_on(tmp_path, data_root,
                                                                                  rejected_output_detector):
    row = one_episode(tmp_path, "rejected_output_test", "nearest")
    assert not row["reason"].startswith("plugin_error"), row
    assert int(row["rejected_frames"]) >= 2, row
    assert row["rejected"].startswith("detector: grasp "), row
    # the loop went on past the rejected frames to an outcome of the grasp itself
    assert row["reason"] in {"success", "grasp_failed", "wrong_object"}, row


@pytest.mark.slow
def test_held_objects_follow_their_trajectory_and_fall_once_released(data_root):
    from tz_maniskill import ManiSkillExecutor, assets
    from tz_maniskill.motion import sample_motion
    from tz_maniskill.runner import make_env

    cfg = ManiSkillExecutor.Config(motion="held")
    obj = assets.prepare(assets.primitive_models()[2])  # a 5 cm cube
    spec = dict(obj.__dict__)
    env = make_env(cfg, [spec], render=False)
    try:
        m = sample_motion(np.random.default_rng(1), (0.0, 0.0), 0.10, np.deg2rad(45), 0.03)
        env.reset(seed=1, options=dict(motion=m.to_dict(), offsets=[[0.0, 0.0, 0.0]]))
        u = env.unwrapped
        errs = []
        for _ in range(40):  # 2 s
            u.advance(None, 1)
            ref = m.object_pose(u.sim_time, np.zeros(3))
            errs.append(np.linalg.norm(u.object_poses()[0, :2, 3] - ref[:2]))
        assert max(errs[5:]) < 0.005  # tracks the path within 5 mm
        # Lift it by hand above the table, release: gravity brings it back down.
        from mani_skill.utils.structs.pose import Pose
        import torch

        u.objects[0].set_pose(Pose.create_from_pq(torch.tensor([[0.0, 0.0, 0.10]])))
        u.release()
        u.advance(None, 20)
        assert u.object_poses()[0, 2, 3] < 0.01
    finally:
        env.close()


@pytest.mark.slow
def test_objects_under_physics_ride_the_tray_by_friction_alone(data_root):
    from tz_maniskill import ManiSkillExecutor, assets
    from tz_maniskill.env import TRAY_THICKNESS
    from tz_maniskill.motion import sample_motion
    from tz_maniskill.runner import make_env

    obj = assets.prepare(assets.primitive_models()[2])  # a 5 cm cube
    env = make_env(ManiSkillExecutor.Config(motion="physics"), [dict(obj.__dict__), dict(obj.__dict__, name="cube2")], render=False)
    try:
        m = sample_motion(np.random.default_rng(1), (0.0, 0.0), 0.10, np.deg2rad(45), 0.12)
        offsets = np.array([[0.0, 0.0, 0.0], [0.09, 0.0, 0.5]])
        env.reset(seed=1, options=dict(motion=m.to_dict(), offsets=offsets.tolist()))
        u = env.unwrapped
        assert u.support_top() == TRAY_THICKNESS and not u.driving
        start = u.object_poses()[:, :2, 3].copy()
        errs = []
        for _ in range(40):  # 2 s
            u.advance(None, 1)
            ref = np.stack([m.object_pose(u.sim_time, o)[:2] for o in offsets])
            errs.append(np.linalg.norm(u.object_poses()[:, :2, 3] - ref, axis=1).max())
        moved = np.linalg.norm(u.object_poses()[:, :2, 3] - start, axis=1)
        assert moved.min() > 0.02  # carried along
        assert max(errs) < 0.005  # by friction, with the tray (no drive: they only slip a little at the start)
        assert np.allclose(u.object_poses()[:, 2, 3], TRAY_THICKNESS, atol=2e-3)  # standing on it
    finally:
        env.close()


@pytest.mark.slow
def test_crossing_objects_under_physics_pass_each_other_and_the_judge_tells_them_apart(data_root):
    from tz_maniskill import ManiSkillExecutor, assets
    from tz_maniskill.judge import Judge
    from tz_maniskill.motion import crossing_layout, sample_motion
    from tz_maniskill.runner import make_env
    from tz_maniskill.stats import EpisodeStats
    from tracking_zoo.geometry import make_pose

    obj = assets.prepare(assets.primitive_models()[2])  # a 5 cm cube
    specs = [dict(obj.__dict__, name=f"cube#{k}") for k in range(3)]
    env = make_env(ManiSkillExecutor.Config(motion="physics"), specs, render=False)
    try:
        rng = np.random.default_rng(2)
        base, cross = crossing_layout(rng, np.full(3, obj.radius_xy), 0.05, first_meeting_s=(1.0, 1.2))
        m = sample_motion(rng, (0.0, 0.0), 0.05, np.deg2rad(45), 0.15)
        env.reset(seed=2, options=dict(motion=m.to_dict(), offsets=base.tolist(), crossing=cross.to_dict()))
        u = env.unwrapped
        assert list(u.pushed) == [True, True, False]
        errs, gaps = [], []
        for _ in range(50):  # 2.5 s: past the first meeting
            u.advance(None, 1)
            xy = u.object_poses()[:, :2, 3]
            errs.append(max(np.linalg.norm(xy[i] - u.support_pose(i)[:2, :2] @ base[i, :2] - u.support_pose(i)[:2, 3])
                            for i in range(3)))
            gaps.append(np.linalg.norm(xy[0] - xy[1]))
        assert max(errs) < 0.005  # each on its lane, where the crossing carries it
        assert min(gaps) < 2 * obj.radius_xy + 0.016  # passed side by side
        assert (u.object_poses()[:, 2, 3] > 0.005).all()  # still standing on the tray
        # Which cube a top-down grasp closes on, from the cubes' shapes at their true poses.
        stats = EpisodeStats()
        judge = Judge(u, ["cube"] * 3, stats)
        R = np.stack([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]], axis=1)  # approach down, close along x
        for k in range(3):
            centre = u.object_poses()[k, :3, 3] + np.array([0.0, 0.0, 0.035])
            assert judge.object_closed_on(make_pose(R, centre), 0.08, 0.03) == k
        assert judge.object_closed_on(make_pose(R, np.array([0.3, 0.3, 0.05])), 0.08, 0.03) == -1
        # A lifted crossing cube is pushed no more.
        from mani_skill.utils.structs.pose import Pose
        import torch

        u.objects[0].set_pose(Pose.create_from_pq(torch.tensor([[0.0, 0.3, 0.2]])))
        u.advance(None, 1)
        assert list(u.pushed) == [False, True, False]
    finally:
        env.close()


@pytest.mark.slow
def test_a_multi_object_episode_records_which_object_the_fingers_closed_on(tmp_path, data_root, topdown_detector):
    row = one_episode(tmp_path, "topdown_test", "nearest", scenes="multi")
    assert row["kind"] == "multi" and row["reason"] in REASONS, row
    # the look-alikes came within a hand's width of the target while it was tracked
    assert float(row["neighbour_min_m"]) < 0.12, row
    if row["reason"] in {"success", "grasp_failed", "wrong_object"}:
        assert row["on_target_at_close"] in {"True", "False"} and row["object_at_close"], row
        assert row["reason"] != "success" or row["on_target_at_close"] == "True", row
        assert row["reason"] != "wrong_object" or row["on_target_at_close"] == "False", row
    else:
        assert row["on_target_at_close"] == "" and row["object_at_close"] == "", row
    # when the target was first lost: given exactly when it was lost at all
    lost = int(row["lost_ticks"]) > 0
    assert np.isfinite(float(row["first_lost_s"])) == lost == np.isfinite(float(row["tracked_before_lost"])), row
    if lost:
        assert 0 <= float(row["first_lost_s"]) <= float(row["sim_s"]) and float(row["tracked_before_lost"]) <= int(row["ticks"]), row


@pytest.mark.slow
def test_an_approach_called_off_on_the_object_is_counted_as_pressing_on_it(tmp_path, data_root, topdown_detector,
                                                                           shifted_tracker):
    # The tracked grasp 3.5 cm to the side along its closing axis: one open finger comes down on the box's top.
    # The tray stands still, so that where the finger comes down does not hang on the motion estimate.
    row = one_episode(tmp_path, "topdown_test", "shifted_test", max_tracking_s=4.0, centre_reach_m=0.0, max_speed_mps=0.0)
    assert row["reason"] != "success", row
    assert 1 <= int(row["aborts_on_object"]) <= int(row["aborts"]), row
    assert int(row["aborts_on_neighbour"]) == 0, row  # the scene's one object is the target


@pytest.mark.slow
def test_the_judge_tells_a_finger_pressing_on_the_target_from_one_on_a_neighbour_or_the_tray(data_root):
    from tz_maniskill import ManiSkillExecutor, assets
    from tz_maniskill.arm import Arm
    from tz_maniskill.judge import Judge
    from tz_maniskill.motion import sample_motion
    from tz_maniskill.runner import make_env
    from tz_maniskill.stats import EpisodeStats

    cfg = ManiSkillExecutor.Config(motion="physics")
    model = assets.primitive_models()[2]  # a 5 cm cube
    spec = dict(assets.prepare(model).__dict__)
    env = make_env(cfg, [dict(spec, name="cube#0"), dict(spec, name="cube#1")], render=False)
    try:
        still = sample_motion(np.random.default_rng(0), (0.0, 0.0), 0.0, 0.0, 0.0)
        env.reset(seed=0, options=dict(motion=still.to_dict(), offsets=[[0.0, 0.0, 0.0], [0.15, 0.0, 0.0]]))
        u = env.unwrapped
        arm, judge = Arm(u, cfg), Judge(u, ["cube", "cube"], EpisodeStats())
        judge.target = 0
        ready = arm.go_ready()
        assert ready is not None
        cubes = u.object_poses()[:, :3, 3]
        top = cubes[0, 2] + float(model.mesh.extents[2])
        y = ready[:3, 1]  # the closing axis: the open fingers' pads lie 4-5.5 cm either side of the TCP
        pressed = {}
        for where, point in (("air", None), ("target", np.array([cubes[0, 0], cubes[0, 1], top])),
                             ("neighbour", np.array([cubes[1, 0], cubes[1, 1], top])),
                             ("tray", np.array([-0.1, 0.15, u.support_top()]))):
            goal = ready.copy()
            if point is None:
                goal[2, 3] = top + 0.10
            else:
                # one finger over the point, its tip (1 cm beyond the TCP) commanded 1 cm below it
                goal[:3, 3] = point - 0.047 * y
                goal[2, 3] = point[2] + 0.01 - 0.01
            above = goal.copy()
            above[2, 3] = top + 0.06
            arm.move_to(above, 1.0)
            arm.move_to(goal, 0.5)
            arm.advance(0.3)
            pressed[where] = judge.fingers_pressed_on()
        # (on an object, on the tray, on an object other than the target)
        assert pressed == {"air": (False, False, False), "target": (True, False, False),
                           "neighbour": (True, False, True), "tray": (False, True, False)}, pressed
    finally:
        env.close()
