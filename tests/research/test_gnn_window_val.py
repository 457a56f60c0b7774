"""research/scripts/gnn_window_val.py: two checkpoints scored on the same validation windows."""

from __future__ import annotations

from dataclasses import asdict

import torch

import gnn_window_val
from tz_gnn.checkpoint import save_checkpoint
from tracking_zoo.paths import project_root
from tz_gnn.model import GnnNet

SET = ["train.data=own", "train.grasps_per_frame=32"]


def _checkpoint(folder, mcfg, seed):
    torch.manual_seed(seed)
    net = GnnNet(mcfg)
    path = folder / "gnn.pt"
    folder.mkdir()
    save_checkpoint(path, {"state_dict": net.state_dict(), "arch": asdict(mcfg)}, {"config": {"model": asdict(mcfg)}})
    return str(path)


def test_the_same_weights_score_the_same_and_the_table_has_a_row_each(tiny, tmp_path, run_script):
    a, b = _checkpoint(tmp_path / "a", tiny, 0), _checkpoint(tmp_path / "b", tiny, 0)
    rows = gnn_window_val.score([a, b], str(project_root() / "configs" / "train" / "gnn.yaml"), 2, SET)
    assert [r["checkpoint"] for r in rows] == [a, b] and rows[0]["features"] == "encoder"
    assert 0.0 <= rows[0]["top1_within_gate"] <= 1.0
    assert {k: rows[0][k] for k in gnn_window_val.COLUMNS} == {k: rows[1][k] for k in gnn_window_val.COLUMNS}
    out = run_script(gnn_window_val, a, "--config", "configs/train/gnn.yaml", "--windows", 1, "--markdown",
                     "--set", *SET).splitlines()
    assert out[0].startswith("| checkpoint | features |") and out[2].startswith(f"| `{a}` | encoder |")
