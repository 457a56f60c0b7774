"""Checkpoint save/load: round trip, sha256 and truncation errors, architecture mismatch."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from tracking_zoo.atomic import sha256_file
from tracking_zoo.errors import CheckpointError
from tz_graspnet import NetConfig
from tz_graspnet import checkpoint as ck
from tz_graspnet.model import GraspNet


def _tiny() -> NetConfig:
    return NetConfig(num_views=12, sa_npoints=[64, 32, 16, 8], sa_nsamples=[4, 4, 4, 4],
                     sa_mlps=[[8, 8], [8, 16], [16, 16], [16, 16]], fp_mlps=[[16], [16]], crop_nsample=4, crop_mlp=[8, 16])


def _saved(tmp_path: Path) -> tuple[Path, GraspNet]:
    net = GraspNet(_tiny())
    ck.save(tmp_path / "g.pt", net.state_dict(), net.cfg, {"steps": 3, "val": {"ap": 0.1}}, shared_manifest=True)
    return tmp_path / "g.pt", net


def test_round_trip_and_manifest(tmp_path: Path) -> None:
    path, net = _saved(tmp_path)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["file"] == "g.pt" and manifest["sha256"] == sha256_file(path) and manifest["steps"] == 3
    blob, cfg, m = ck.load(path, expected=_tiny())
    assert cfg == _tiny() and m["val"]["ap"] == 0.1
    other = GraspNet(cfg)
    ck.load_into(other, blob, str(path))
    for a, b in zip(net.state_dict().values(), other.state_dict().values()):
        assert torch.equal(a, b)


def test_truncated_file_is_a_checkpoint_error(tmp_path: Path) -> None:
    path, _ = _saved(tmp_path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="sha256.*truncated"):
        ck.load(path)


def test_sha_mismatch_is_a_checkpoint_error(tmp_path: Path) -> None:
    path, _ = _saved(tmp_path)
    m = json.loads((tmp_path / "manifest.json").read_text())
    m["sha256"] = "0" * 64
    (tmp_path / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(CheckpointError, match="sha256"):
        ck.load(path)


def test_missing_manifest_and_missing_file(tmp_path: Path) -> None:
    path, _ = _saved(tmp_path)
    (tmp_path / "manifest.json").unlink()
    with pytest.raises(CheckpointError, match="no manifest"):
        ck.load(path)
    with pytest.raises(CheckpointError, match="does not exist"):
        ck.load(tmp_path / "nope.pt")


def test_architecture_mismatch(tmp_path: Path) -> None:
    path, _ = _saved(tmp_path)
    wrong = _tiny()
    wrong.crop_mlp = [8, 32]
    with pytest.raises(CheckpointError, match="crop_mlp"):
        ck.load(path, expected=wrong)
    blob, _, _ = ck.load(path)
    with pytest.raises(CheckpointError, match="does not fit"):
        ck.load_into(GraspNet(wrong), blob, str(path))
