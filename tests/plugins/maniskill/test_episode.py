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
def test_one_real_episode_with_the_nearest_tracker(tmp_path, data_root, topdown_detector):
    cfg = validate(OmegaConf.create({
        "experiment": "executor_ci", "mode": "executor", "seed": 0,
        "detector": {"name": "topdown_test"}, "tracker": {"name": "nearest"},
        "executor": {"name": "maniskill", "episodes": 1, "scenes": "single", "episode_limit": 1, "objects": "seen"},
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
    # this scene and seed are grasped and lifted (a real lift: gravity is on once the gripper closes).
    assert summary["successes"] == 1, row
    assert float(row["lift_m"]) >= 0.10
    # The recording holds the camera image, the cloud, the tracked grasp and the TCP.
    from rerun.chunk import RrdReader

    reader = RrdReader(str(run.path / "recordings" / "episode_000.rrd"))
    paths = {c.entity_path for c in reader.stream(store=reader.recordings()[0])}
    assert {"/camera/rgb", "/world/cloud", "/world/tracked_grasp", "/world/tcp"} <= paths
    assert (run.path / "recording.rrd").is_file()


@pytest.mark.slow
def test_objects_follow_their_trajectory_and_fall_once_released(data_root):
    from tz_maniskill import ManiSkillExecutor, assets
    from tz_maniskill.motion import sample_motion
    from tz_maniskill.runner import make_env

    cfg = ManiSkillExecutor.Config()
    obj = assets.prepare(assets.primitive_models()[2])  # a 5 cm cube
    spec = dict(obj.__dict__)
    env = make_env(cfg, [spec])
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
