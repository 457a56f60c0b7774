import json
from dataclasses import asdict

from omegaconf import OmegaConf

from tz_gnn import GnnTracker


def test_trains_writes_checkpoint_and_resumes(tmp_path, tiny):
    cfg = OmegaConf.create({
        "tracker": {"name": "gnn", "model": asdict(tiny)},
        "train": {"data": "own", "out": str(tmp_path / "ck" / "gnn.pt"), "work_dir": str(tmp_path / "work"), "steps": 2,
                  "targets": 4, "grasps_per_frame": 32, "val_windows": 1, "val_every": 1000, "log_every": 1,
                  "refine_after": 1, "device": "cpu"},
    })
    path = GnnTracker.train(cfg)
    manifest = json.loads((path.parent / "manifest.json").read_text())
    assert path.is_file() and manifest["steps"] == 2 and 0.0 <= manifest["val"]["top1_within_gate"] <= 1.0
    assert set(manifest["final_losses"]) == {"loss", "loss_c", "loss_rt"}
    assert (tmp_path / "work" / "train.log").read_text().count("step ") >= 2
    cfg.train.steps = 3
    GnnTracker.train(cfg)
    assert json.loads((path.parent / "manifest.json").read_text())["steps"] == 3
    assert "step 3 " in (tmp_path / "work" / "train.log").read_text()


def test_moving_synth_windows_give_detections_with_labels(tiny):
    """train.data=moving_synth: a reference frame and later frames of a generated training sequence, antipodal
    grasps on each, object labels from the closing region, and positives in every batch row set."""
    import numpy as np

    from tz_gnn.settings import TrainConfig
    from tz_gnn.stream_windows import StreamWindows
    from tz_gnn.train import make_batch

    gen = StreamWindows(length=3, grasps=32, detector_grasps=64, frames=4)
    rng = np.random.default_rng(0)
    first, second = gen.window(rng), gen.window(rng)  # 4 frames -> 2 windows of a reference + 2 later frames
    assert len(first) == len(second) == 3
    assert set(second[0].obj_poses) == set(first[0].obj_poses)  # both cut from one sequence
    for f in first:
        assert f.points.shape[1] == 3 and f.grasp_R.shape == (32, 3, 3) and f.grasp_t.shape == (32, 3)
        assert set(np.unique(f.grasp_obj)) <= set(f.obj_poses) | {0}
    b = make_batch(first, tiny, TrainConfig(targets=4, grasps_per_frame=32), rng)
    assert b["labels"].shape == (2, 4 + 32, 32)
    assert b["labels"][:, :4].any(-1).float().mean() > 0.5  # most targets have a correspondence


def test_follow_training_places_the_reference_side_with_one_rigid_error_per_object(tiny):
    """train.follow_noise_*: the batch holds where the hybrid pipeline would place the reference side
    (each object's grasps moved rigidly, off by a random error), and the window runs on it."""
    import numpy as np
    import torch

    from tz_gnn.model import GnnNet
    from tz_gnn.settings import TrainConfig
    from tz_gnn.train import misplace, forward_window, make_batch

    rng = np.random.default_rng(3)
    t = rng.normal(size=(12, 3)) * 0.05
    R = np.stack([np.eye(3)] * 12)
    obj = np.repeat([1, 2, 3], 4)
    R2, t2 = misplace(R, t, obj, 0.02, np.deg2rad(15), rng)
    for o in (1, 2, 3):  # rigid within an object: pairwise distances kept
        s = obj == o
        d0 = np.linalg.norm(t[s][:, None] - t[s][None], axis=-1)
        assert np.allclose(d0, np.linalg.norm(t2[s][:, None] - t2[s][None], axis=-1))
        assert not np.allclose(t[s], t2[s])
    assert np.allclose(np.einsum("nji,njk->nik", R2, R2), np.eye(3))

    from tz_gnn.synth import WindowGenerator

    frames = WindowGenerator(3, 32).window(np.random.default_rng(7))
    cfg = TrainConfig(targets=4, grasps_per_frame=32, follow_noise_t=0.02, follow_noise_deg=15)
    b = make_batch(frames, tiny, cfg, np.random.default_rng(0))
    assert b["place_R"].shape == (2, 4 + 32, 3, 3) and b["place_t"].shape == (2, 4 + 32, 3)
    plain_cfg = TrainConfig(targets=4, grasps_per_frame=32, follow_noise_t=0.0, follow_noise_deg=0.0)
    plain = make_batch(frames, tiny, plain_cfg, np.random.default_rng(0))
    assert "place_R" not in plain
    torch.manual_seed(0)
    net = GnnNet(tiny)
    S_follow = forward_window(net, b, refine=False)["S"]
    S_plain = forward_window(net, plain, refine=False)["S"]
    assert S_follow.shape == S_plain.shape and not torch.allclose(S_follow, S_plain)


def test_init_starts_from_a_checkpoint_with_its_steps_and_phases(tmp_path, tiny):
    """train.init: a new run starts at the checkpoint's weights, step count and phases, and adds a phase
    when its data differ."""
    base = {"tracker": {"name": "gnn", "model": asdict(tiny)},
            "train": {"data": "own", "targets": 4, "grasps_per_frame": 32, "val_windows": 1, "val_every": 1000,
                      "log_every": 1, "refine_after": 1, "device": "cpu"}}
    first = GnnTracker.train(OmegaConf.merge(base, {"train": {"out": str(tmp_path / "a" / "gnn.pt"),
                                                              "work_dir": str(tmp_path / "wa"), "steps": 2}}))
    second = GnnTracker.train(OmegaConf.merge(base, {"train": {
        "out": str(tmp_path / "b" / "gnn.pt"), "work_dir": str(tmp_path / "wb"), "steps": 3, "init": str(first),
        "follow_noise_t": 0.0, "follow_noise_deg": 0.0}}))
    m = json.loads((second.parent / "manifest.json").read_text())
    first_phases = json.loads((first.parent / "manifest.json").read_text())["data"]["phases"]
    assert m["steps"] == 3 and m["data"]["phases"][: len(first_phases)] == first_phases
    assert m["data"]["phases"][-1] == {"data": "own", "from_step": 2}


def test_the_paper_sizes_train_and_track_from_their_configs(tmp_path, window):
    """configs/train/gnn_paper.yaml and configs/tracker/gnn_paper.yaml: the paper's sizes train (one
    step, small clouds), give a checkpoint over the 25 MB that may be committed, and track with it."""
    import numpy as np

    from .conftest import as_frames
    from tracking_zoo.config import build, compose
    from tracking_zoo.paths import project_root

    small = ["tracker.model.encoder_points=256", "tracker.model.crop_points=1024"]
    cfg = compose(project_root() / "configs/train/gnn_paper.yaml", small + [
        f"train.out={tmp_path / 'paper.pt'}", f"train.work_dir={tmp_path / 'work'}", "train.data=own", "train.steps=1",
        "train.targets=2", "train.grasps_per_frame=16", "train.val_windows=1", "train.val_every=1000",
        "train.refine_after=0", "train.device=cpu"])
    assert (cfg.tracker.model.model_dim, cfg.tracker.model.rounds, cfg.tracker.model.crop_samples,
            cfg.tracker.model.temporal_layers, cfg.tracker.model.window) == (256, 4, 256, 12, 5)
    path = GnnTracker.train(cfg)
    assert path.stat().st_size > 25e6  # why these sizes are not the shipped default
    manifest = json.loads((path.parent / "manifest.json").read_text())
    assert manifest["config"]["model"]["temporal_dim"] == 512 and manifest["steps"] == 1 and manifest["parameters"] > 3e7
    tcfg = compose(project_root() / "configs/experiment/table1_paper.yaml", small + [f"tracker.checkpoint={path}",
                                                                                   "tracker.device=cpu"])
    tracker = build("tracker", tcfg.tracker)
    frames, dets = as_frames(window)
    tracker.reset(frames[0], dets[0], dets[0].grasps[:3].with_columns(track_ids=np.arange(3)))
    for f, d in zip(frames[1:], dets[1:]):
        out = tracker.update(f, d)
        assert set(out.track_ids.tolist()) <= {0, 1, 2}


def test_rollout_places_each_later_frame_where_the_picks_before_put_it(tiny):
    """train.rollout: a target sits at its pick of the frame before and its object's other grasps move
    with it; the first later frame is placed as follow training places it, the next ones differ."""
    import numpy as np
    import torch

    from tz_gnn.model import GnnNet
    from tz_gnn.settings import TrainConfig
    from tz_gnn.synth import WindowGenerator
    from tz_gnn.train import forward_window, make_batch, placed_at_picks

    obj = torch.tensor([1, 2, 1, 1, 2, 3, 0])  # 2 targets (objects 1, 2), then 5 context rows
    move_R, move_t = torch.eye(3).repeat(7, 1, 1), torch.arange(21, dtype=torch.float32).reshape(7, 3) * 0.01
    base_R, base_t = move_R.clone(), move_t + 0.5
    R, t = placed_at_picks(base_R, base_t, move_R, move_t, obj, move_R[:2], move_t[:2])
    assert torch.allclose(t[[0, 1, 2, 3, 4]], move_t[[0, 1, 2, 3, 4]]) and torch.allclose(t[5:], base_t[5:])
    shift = torch.tensor([0.03, 0.0, 0.0])
    R, t = placed_at_picks(base_R, base_t, move_R, move_t, obj, move_R[:2], move_t[:2] + torch.stack([shift, 0 * shift]))
    assert torch.allclose(t[[0, 2, 3]], move_t[[0, 2, 3]] + shift) and torch.allclose(t[[1, 4]], move_t[[1, 4]])
    assert torch.allclose(R, move_R)

    frames = WindowGenerator(4, 32).window(np.random.default_rng(7))
    kw = dict(targets=4, grasps_per_frame=32, follow_noise_t=0.02, follow_noise_deg=15)
    b = make_batch(frames, tiny, TrainConfig(rollout=True, **kw), np.random.default_rng(0))
    follow = make_batch(frames, tiny, TrainConfig(**kw), np.random.default_rng(0))
    assert b["move_R"].shape == (3, 4 + 32, 3, 3) and b["rows_obj"].shape == (4 + 32,)
    torch.manual_seed(0)
    net = GnnNet(tiny)
    S, S_follow = forward_window(net, b, refine=False)["S"], forward_window(net, follow, refine=False)["S"]
    assert S.shape == S_follow.shape == (3, 4 + 32, 32)
    assert torch.allclose(S[0], S_follow[0], atol=1e-5) and not torch.allclose(S[1:], S_follow[1:])
