"""Training bookkeeping: a resumed run whose val set changed re-measures the shipped weights first."""

from __future__ import annotations

from pathlib import Path

import torch

from tz_graspnet import TrainConfig
from tz_graspnet import checkpoint as ckpt_io
from tz_graspnet import train as T
from tz_graspnet.model import GraspNet


def test_changed_val_set_rebaselines_the_shipped_weights(tmp_path: Path, monkeypatch) -> None:
    tc = TrainConfig()
    torch.manual_seed(0)
    shipped_net = GraspNet(tc.net)
    shipped = tmp_path / T.SHIPPED
    ckpt_io.save(shipped, shipped_net.state_dict(), tc.net, {}, shared_manifest=True)
    seen = {}

    def fake_validate(net, data, tc_, device, max_frames):
        seen["weights"] = [p.detach().clone() for p in net.parameters()]
        return {"ap": 0.07, "ap_mu04": 0.03, "ap_mu08": 0.1, "frames": max_frames}

    monkeypatch.setattr(T, "validate", fake_validate)
    state = {"step": 40, "best_ap": 0.5, "best_step": 20, "bad_vals": 5, "val": [], "val_set": ["val_0000:0"]}
    T.rebaseline(state, shipped, None, tc, torch.device("cpu"), ["val_0000:0", "val_0001:0"])
    # the shipped weights were measured, not the current ones
    assert all(torch.equal(a, b) for a, b in zip(seen["weights"], shipped_net.parameters()))
    assert state["best_ap"] == 0.07 and state["bad_vals"] == 0
    assert state["val"][-1]["step"] == 20 and state["val"][-1]["rebaselined_at_step"] == 40
