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
