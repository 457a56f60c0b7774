"""Generation: identical bytes from the same config, atomic folders, split settings."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tracking_zoo.errors import ConfigError


def _files(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.mark.slow
def test_regenerating_gives_identical_bytes(tiny_split, tmp_path, monkeypatch):
    ds, folder, _, _ = tiny_split
    monkeypatch.setenv("TRACKING_ZOO_DATA", str(tmp_path / "again"))
    again = ds.prepare("tiny", progress=False)
    assert again != folder and again.name == folder.name  # same config hash, another root
    a, b = _files(folder), _files(again)
    assert sorted(a) == ["MANIFEST.json", "objects.npz", "seq_0000.npz", "seq_0001.npz"]
    assert a == b


def test_split_folder_and_manifest(tiny_split):
    ds, folder, seqs, _ = tiny_split
    assert folder.parent.name == "moving_synth" and folder.name.startswith("tiny-")
    manifest = json.loads((folder / "MANIFEST.json").read_text())
    assert manifest["format_version"] == 1 and manifest["split"] == "tiny"
    assert [s.name for s in seqs] == ["tiny_0000", "tiny_0001"]
    assert ds.prepare("tiny", progress=False) == folder  # cached: found, not regenerated


def test_frames_and_references(tiny_split):
    _, _, seqs, _ = tiny_split
    for seq in seqs:
        frames = list(seq.frames())
        assert len(frames) == seq.num_frames == 4
        for j, f in enumerate(frames):
            assert f.points.shape == (3000, 3) and f.colors.shape == (3000, 3)
            assert f.image_size == (160, 90) and f.index == j
            assert np.isclose(f.timestamp, j / 10.0)
        refs = seq.references
        assert len(refs) == 10
        assert list(refs.track_ids) == list(range(10))
        assert np.all(refs.scores >= 1.1 - 0.4 - 1e-9)  # mu <= 0.4
        assert set(refs.object_ids) <= set(range(1, 4))
        moving = seq.moving_ids()
        assert np.isin(refs.object_ids, list(moving)).mean() >= 0.7
        dt = np.linalg.norm(refs.translations[:, None] - refs.translations[None], axis=-1)
        assert dt[~np.eye(10, dtype=bool)].min() >= 0.03  # NMS-separated (3 cm apart)
        assert seq.truth().frames[0].presence.all()  # chosen visible in frame 0


def test_other_config_other_folder(tiny_split, monkeypatch):
    from tz_moving_synth.generate import split_hash

    ds, _, _, _ = tiny_split
    cfg = ds.cfg
    h = split_hash(cfg, "tiny", {"a": "1"})
    cfg2 = type(cfg)(**{**cfg.__dict__, "seed": 1})
    assert split_hash(cfg2, "tiny", {"a": "1"}) != h
    assert split_hash(cfg, "tiny", {"a": "2"}) != h  # a changed mesh changes the folder


def test_failed_generation_leaves_no_folder(helpers, tmp_path, monkeypatch):
    from tz_moving_synth import MovingSynthDataset, generate

    monkeypatch.setenv("TRACKING_ZOO_DATA", str(tmp_path / "data"))
    meshes = helpers.write_meshes(tmp_path / "meshes")
    ds = MovingSynthDataset(helpers.tiny_config(meshes))
    real = generate.generate_sequence

    def failing(cfg, split, index, *a, **k):
        if index == 1:
            raise KeyboardInterrupt  # interrupted half way
        return real(cfg, split, index, *a, **k)

    monkeypatch.setattr(generate, "generate_sequence", failing)
    with pytest.raises(KeyboardInterrupt):
        ds.prepare("tiny", progress=False)
    root = tmp_path / "data" / "moving_synth"
    assert list(root.iterdir()) == []  # neither a final folder nor a temp folder remains


def test_unknown_split_and_bad_split_settings(helpers, tmp_path):
    from tz_moving_synth import MovingSynthDataset

    ds = MovingSynthDataset(helpers.tiny_config(tmp_path, scene_type="piles"))
    with pytest.raises(ConfigError, match="no split 'tiniest'"):
        ds.prepare("tiniest")
    with pytest.raises(ConfigError, match="scene_type"):
        ds.prepare("tiny")


def test_config_accepts_the_defined_overrides():
    from omegaconf import OmegaConf

    from tz_moving_synth import Config, MovingSynthDataset

    base = OmegaConf.structured(Config)
    over = OmegaConf.from_dotlist(["splits.seen.objects=/some/meshes", "splits.seen.sequences=3", "splits.seen.frames=7"])
    cfg = OmegaConf.to_object(OmegaConf.merge(base, over))
    assert cfg.splits["seen"].objects == "/some/meshes" and cfg.splits["seen"].sequences == 3 and cfg.splits["seen"].frames == 7
    assert cfg.splits["novel"].sequences == 20 and cfg.splits["identical"].scene_type == "identical"
    assert (cfg.width, cfg.height, cfg.num_points, cfg.fps) == (640, 360, 20000, 10.0)
    assert MovingSynthDataset(cfg).splits() == ["quickstart", "val", "seen", "similar", "novel", "identical"]


@pytest.mark.slow
def test_identical_scene(helpers, tmp_path, monkeypatch):
    """Copies of one object, passing within 2 cm of each other and never interpenetrating."""
    from tz_moving_synth.collision import Collider
    from tz_moving_synth.generate import generate_sequence

    monkeypatch.setenv("TRACKING_ZOO_DATA", str(tmp_path / "data"))
    meshes = helpers.write_meshes(tmp_path / "meshes")
    cfg = helpers.tiny_config(meshes, scene_type="identical", frames=6, min_objects=2, max_objects=3)
    models = helpers.models_of(meshes)
    arrays, entry = generate_sequence(cfg, "tiny", 0, list(models.values()), with_references=False)
    assert len(set(entry["object_names"])) == 1 and len(entry["object_names"]) >= 2
    W = np.einsum("tij,tkjl->tkil", arrays["camera_poses"], arrays["object_poses"])
    mesh = models[entry["object_names"][0]].mesh
    col = Collider([mesh] * W.shape[1])
    gaps = [col.clearance(i, j, W[t, i], W[t, j]) for t in range(len(W)) for i in range(W.shape[1]) for j in range(i + 1, W.shape[1])]
    assert min(gaps) > 0.0
    assert entry["min_clearance_m"] <= 0.02
