"""Stress axes of moving_synth: speed scale, camera rate, occlusion gaps, crossing identical copies."""

from __future__ import annotations

import json

import numpy as np
import pytest
from omegaconf import OmegaConf

from tracking_zoo.errors import ConfigError


def test_default_stress_settings_keep_the_split_hash(helpers, tmp_path):
    from tz_moving_synth.generate import STRESS_DEFAULTS, cfg_dict, split_hash

    cfg = helpers.tiny_config(tmp_path)
    plain = cfg_dict(cfg)
    for key in STRESS_DEFAULTS:
        plain["splits"]["tiny"].pop(key)  # a config written before the stress axes existed
    h = split_hash(cfg, "tiny", {"a": "1"})
    assert split_hash(OmegaConf.create(plain), "tiny", {"a": "1"}) == h
    assert split_hash(helpers.tiny_config(tmp_path, speed_scale=2.0), "tiny", {"a": "1"}) != h
    assert split_hash(helpers.tiny_config(tmp_path, occlusion_frames=3), "tiny", {"a": "1"}) != h


def test_speed_scale_and_rate_reach_the_motion_model(helpers, tmp_path):
    from tz_moving_synth.generate import motion_settings, split_config

    base = motion_settings(helpers.tiny_config(tmp_path), False, split_config(helpers.tiny_config(tmp_path), "tiny"))
    cfg = helpers.tiny_config(tmp_path, speed_scale=2.5, fps=2.5)
    fast = motion_settings(cfg, False, split_config(cfg, "tiny"))
    assert (base.fps, base.substeps) == (10.0, 2)  # the default motion is unchanged
    assert fast.fps == 2.5 and fast.substeps == 8  # sub-steps stay 1/20 s long
    assert fast.max_speed == pytest.approx(2.5 * base.max_speed)
    assert fast.min_rot_speed == pytest.approx(2.5 * base.min_rot_speed)


@pytest.mark.parametrize("bad", [{"speed_scale": 0.0}, {"fps": -1.0}, {"occlusion_frames": -2}, {"scene_type": "cross"}])
def test_bad_stress_settings_are_config_errors(helpers, tmp_path, bad):
    from tz_moving_synth.generate import split_config

    with pytest.raises(ConfigError, match="dataset.splits.tiny"):
        split_config(helpers.tiny_config(tmp_path, **bad), "tiny")


@pytest.mark.slow
def test_occluded_crossing_copies_at_a_lower_rate(helpers, tmp_path, monkeypatch):
    from tz_moving_synth import MovingSynthDataset

    monkeypatch.setenv("TRACKING_ZOO_DATA", str(tmp_path / "data"))
    meshes = helpers.write_meshes(tmp_path / "meshes")
    cfg = helpers.tiny_config(meshes, sequences=1, frames=7, scene_type="crossing", fps=5.0,
                              occlusion_frames=2, occlusion_start=3)
    ds = MovingSynthDataset(cfg)
    folder = ds.prepare("tiny", progress=False)
    entry = json.loads((folder / "MANIFEST.json").read_text())["sequences"][0]
    assert len(entry["object_names"]) == 2 and len(set(entry["object_names"])) == 1  # two identical copies
    assert entry["min_clearance_m"] <= 0.02  # they pass close to each other
    seq = ds.sequences("tiny")[0]
    frames, truth = list(seq.frames()), seq.truth()
    assert np.allclose([f.timestamp for f in frames], np.arange(7) / 5.0)
    targets_on = set(seq.references.object_ids.tolist())
    for j, ft in enumerate(truth.frames):
        on_target = np.isin(ft.point_object_ids, list(targets_on)).any()
        if j in (3, 4):  # out of the view: no point of theirs, absent, yet their poses stay the truth
            assert not on_target and not ft.presence.any()
            assert set(ft.object_ids.tolist()) >= targets_on
        else:
            assert on_target
    assert truth.frames[5].presence.any()  # they come back
