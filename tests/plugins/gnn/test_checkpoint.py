import json
from dataclasses import asdict

import pytest
import torch

from tracking_zoo.errors import CheckpointError
from tz_gnn.checkpoint import load_checkpoint, save_checkpoint
from tz_gnn.model import GnnNet


def _save(tmp_path, tiny):
    net = GnnNet(tiny)
    path = tmp_path / "gnn.pt"
    manifest = save_checkpoint(path, {"state_dict": net.state_dict(), "arch": asdict(tiny)}, {"steps": 3, "val": {}})
    return net, path, manifest


def test_round_trip_and_manifest(tmp_path, tiny):
    net, path, manifest = _save(tmp_path, tiny)
    on_disk = json.loads((tmp_path / "manifest.json").read_text())
    assert on_disk == manifest and on_disk["file"] == "gnn.pt" and on_disk["steps"] == 3
    payload, m = load_checkpoint(path, asdict(tiny))
    other = GnnNet(tiny)
    other.load_state_dict(payload["state_dict"])
    for a, b in zip(net.state_dict().values(), other.state_dict().values()):
        assert torch.equal(a, b)


def test_a_second_checkpoint_in_the_folder_is_refused(tmp_path, tiny):
    """One manifest per folder: saving another file there would leave the first unverifiable."""
    net, path, manifest = _save(tmp_path, tiny)
    with pytest.raises(CheckpointError, match="manifest of gnn.pt"):
        save_checkpoint(tmp_path / "other.pt", {"state_dict": net.state_dict(), "arch": asdict(tiny)}, {"steps": 1})
    assert not (tmp_path / "other.pt").exists()
    load_checkpoint(path, asdict(tiny))  # the first still verifies
    save_checkpoint(path, {"state_dict": net.state_dict(), "arch": asdict(tiny)}, {"steps": 4})  # the same file: fine


def test_truncated_file_is_refused(tmp_path, tiny):
    _, path, _ = _save(tmp_path, tiny)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="truncated"):
        load_checkpoint(path)


def test_changed_bytes_fail_the_sha256(tmp_path, tiny):
    _, path, _ = _save(tmp_path, tiny)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(CheckpointError, match="sha256"):
        load_checkpoint(path)


def test_other_architecture_and_missing_files_are_refused(tmp_path, tiny):
    _, path, _ = _save(tmp_path, tiny)
    with pytest.raises(CheckpointError, match="model_dim"):
        load_checkpoint(path, {**asdict(tiny), "model_dim": 64})
    with pytest.raises(CheckpointError, match="does not exist"):
        load_checkpoint(tmp_path / "nope.pt")
    (tmp_path / "manifest.json").unlink()
    with pytest.raises(CheckpointError, match="manifest"):
        load_checkpoint(path)


def test_update_manifest_keeps_the_weights_valid(tmp_path, tiny):
    from tz_gnn.checkpoint import update_manifest

    _, path, _ = _save(tmp_path, tiny)
    update_manifest(path, val={"mgta": 0.5})
    _, m = load_checkpoint(path, asdict(tiny))
    assert m["val"] == {"mgta": 0.5} and m["steps"] == 3


@pytest.mark.parametrize("extra, loads", [({}, True), ({"refine_geometry": 0}, True), ({"refine_geometry": 8}, False)])
def test_an_option_this_code_no_longer_has_must_be_off_in_the_checkpoint(tmp_path, tiny, extra, loads):
    """Architecture keys a checkpoint was written with and the code has since dropped (the refiner's
    crop geometry) load when they are off (0), as the shipped checkpoint's, and are refused when on."""
    net = GnnNet(tiny)
    path = tmp_path / "gnn.pt"
    save_checkpoint(path, {"state_dict": net.state_dict(), "arch": {**asdict(tiny), **extra}}, {"steps": 1})
    if loads:
        load_checkpoint(path, asdict(tiny))
    else:
        with pytest.raises(CheckpointError, match="refine_geometry"):
            load_checkpoint(path, asdict(tiny))
