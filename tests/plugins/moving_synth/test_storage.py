"""Bad data folders and files give a DataError naming the file."""

from __future__ import annotations

import json
import shutil

import pytest

from tracking_zoo.errors import DataError


@pytest.fixture
def copy(tiny_split, tmp_path):
    _, folder, _, _ = tiny_split
    dst = tmp_path / folder.name
    shutil.copytree(folder, dst)
    return dst


def test_missing_folder(tmp_path):
    from tz_moving_synth.storage import open_split

    with pytest.raises(DataError, match="does not exist"):
        open_split(tmp_path / "nope", "tiny")


def test_half_written_folder(copy):
    from tz_moving_synth.storage import open_split

    (copy / "MANIFEST.json").unlink()
    with pytest.raises(DataError, match="MANIFEST.json: missing.*incomplete"):
        open_split(copy, "tiny")


def test_future_format_version(copy):
    from tz_moving_synth.storage import open_split

    m = json.loads((copy / "MANIFEST.json").read_text())
    m["format_version"] = 99
    (copy / "MANIFEST.json").write_text(json.dumps(m))
    with pytest.raises(DataError, match=r"MANIFEST.json: format version 99 is newer"):
        open_split(copy, "tiny")


def test_corrupt_sequence_file(copy):
    from tz_moving_synth.storage import open_split

    path = copy / "seq_0001.npz"
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    seqs = open_split(copy, "tiny")
    list(seqs[0].frames())  # the intact one still loads
    with pytest.raises(DataError, match=r"seq_0001.npz: checksum"):
        list(seqs[1].frames())


def test_truncated_file_without_checksum(copy):
    from tz_moving_synth.storage import open_split

    m = json.loads((copy / "MANIFEST.json").read_text())
    del m["sequences"][0]["sha256"]
    (copy / "MANIFEST.json").write_text(json.dumps(m))
    path = copy / "seq_0000.npz"
    path.write_bytes(path.read_bytes()[:1000])
    with pytest.raises(DataError, match=r"seq_0000.npz: cannot read"):
        open_split(copy, "tiny")[0].truth()


def test_incomplete_folder_is_not_overwritten(tiny_split, tmp_path, monkeypatch):
    ds, folder, _, _ = tiny_split
    monkeypatch.setenv("TRACKING_ZOO_DATA", str(tmp_path))
    target = tmp_path / "moving_synth" / folder.name
    target.mkdir(parents=True)
    with pytest.raises(DataError, match="no MANIFEST.json"):
        ds.prepare("tiny", progress=False)
