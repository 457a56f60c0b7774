import json
from dataclasses import asdict

from omegaconf import OmegaConf

from tz_gnn import GnnTracker


def test_trains_writes_checkpoint_and_resumes(tmp_path, tiny):
    cfg = OmegaConf.create({
        "tracker": {"name": "gnn", "model": asdict(tiny)},
        "train": {"out": str(tmp_path / "ck" / "gnn.pt"), "work_dir": str(tmp_path / "work"), "steps": 2,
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
    first = gen.window(rng)
    assert len(first) == 3 and len(gen._queue) == 1  # 4 frames -> 2 windows of a reference + 2 later frames
    for f in first:
        assert f.points.shape[1] == 3 and f.grasp_R.shape == (32, 3, 3) and f.grasp_t.shape == (32, 3)
        assert set(np.unique(f.grasp_obj)) <= set(f.obj_poses) | {0}
    b = make_batch(first, tiny, TrainConfig(targets=4, grasps_per_frame=32), rng)
    assert b["labels"].shape == (2, 4 + 32, 32)
    assert b["labels"][:, :4].any(-1).float().mean() > 0.5  # most targets have a correspondence
