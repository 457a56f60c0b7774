"""Corrupt checkpoints through every registered detector and tracker that loads one.

A plugin whose ``Config`` has a ``checkpoint`` field pointing at a shipped file gets
these for free: a truncated copy and a copy whose manifest holds a wrong sha256
must each give a CheckpointError naming the weights file, before any weights are used.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import pytest
from eval.synthetic import make_sequence

import tracking_zoo as tz
from tracking_zoo import registry
from tracking_zoo.errors import CheckpointError
from tracking_zoo.paths import resolve_path


def _with_checkpoint() -> list[tuple[str, str]]:
    out = []
    for kind in ("detector", "tracker"):
        for name, info in registry.available(kind).items():
            fields = {f.name: f for f in dataclasses.fields(info.cls.Config)}
            default = getattr(info.cls.Config(), "checkpoint", None) if "checkpoint" in fields else None
            if isinstance(default, str) and default and resolve_path(default).is_file():
                out.append((kind, name))
    return out


PLUGINS = _with_checkpoint()


def _copy(kind: str, name: str, tmp_path: Path) -> Path:
    """The plugin's shipped checkpoint folder copied to ``tmp_path``; returns the copied weights file."""
    src = resolve_path(getattr(registry.get(kind, name).Config(), "checkpoint"))
    dst = tmp_path / src.parent.name
    shutil.copytree(src.parent, dst, ignore=shutil.ignore_patterns("*.tmp", ".*"))
    return dst / src.name


def _exercise(kind: str, name: str, ckpt: Path) -> None:
    """Build the plugin on ``ckpt`` and use it once (a plugin may load its weights lazily)."""
    cls = registry.get(kind, name)
    plugin = cls(dataclasses.replace(cls.Config(), checkpoint=str(ckpt)))
    seq = make_sequence(num_frames=2, seed=2)
    frames = list(seq.frames())
    if kind == "detector":
        plugin.detect(frames[0])
        return
    dets = tz.Detections(seq.references.with_columns(track_ids=-1))
    plugin.reset(frames[0], dets, seq.references)
    plugin.update(frames[1], dets)


def test_the_shipped_checkpoints_are_found():
    assert PLUGINS, "no registered plugin ships a checkpoint: the corrupt-checkpoint tests would test nothing"


@pytest.mark.timeout(300)
@pytest.mark.parametrize("kind,name", PLUGINS)
def test_manifest_with_a_wrong_sha256_is_refused_naming_the_file(kind, name, tmp_path):
    ckpt = _copy(kind, name, tmp_path)
    edited = 0
    for manifest in ckpt.parent.glob("*.json"):
        doc = json.loads(manifest.read_text())
        if isinstance(doc, dict) and doc.get("file", ckpt.name) == ckpt.name and "sha256" in doc:
            doc["sha256"] = "0" * 64
            manifest.write_text(json.dumps(doc))
            edited += 1
    assert edited, f"{name}: no manifest with a sha256 beside {ckpt.name}"
    with pytest.raises(CheckpointError, match=str(ckpt).replace(".", r"\.")):
        _exercise(kind, name, ckpt)


def _damage(data: bytes, how: str) -> bytes:
    if how == "truncated":
        return data[: len(data) // 2]
    mid = len(data) // 2
    return data[:mid] + bytes(b ^ 0xFF for b in data[mid : mid + 8]) + data[mid + 8 :]


@pytest.mark.timeout(300)
@pytest.mark.parametrize("how", ["truncated", "flipped_bytes"])
@pytest.mark.parametrize("kind,name", PLUGINS)
def test_damaged_checkpoint_is_refused_naming_the_file(kind, name, how, tmp_path):
    ckpt = _copy(kind, name, tmp_path)
    ckpt.write_bytes(_damage(ckpt.read_bytes(), how))
    with pytest.raises(CheckpointError, match=str(ckpt).replace(".", r"\.")):
        _exercise(kind, name, ckpt)
