"""Training on a detector's own features: the feature cache of the training stream, and one short stretch."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pytest
from omegaconf import OmegaConf

import tracking_zoo as tz
from fakes import make_plugin_module

CALLS = {"n": 0}


class FeaturedDetector(tz.Detector):
    """The antipodal detector's grasps with 8-d seed features (from each grasp's centre) and a global feature."""

    name = "fake_featured"

    @dataclass
    class Config:
        num_grasps: int = 64

    def detect(self, frame: tz.Frame) -> tz.Detections:
        from tz_antipodal import AntipodalDetector

        CALLS["n"] += 1
        g = AntipodalDetector(AntipodalDetector.Config(num_grasps=self.cfg.num_grasps)).detect(frame).grasps
        t = g.translations.astype(np.float32)
        seeds = np.concatenate([t, t**2, np.ones((len(t), 1)), np.linalg.norm(t, axis=1, keepdims=True)], 1).astype(np.float32)
        return tz.Detections(g, seeds, seeds.mean(0) if len(seeds) else np.zeros(8, np.float32))


@pytest.fixture
def featured(register_plugin):
    register_plugin(make_plugin_module("tests-featured", register_detectors=[FeaturedDetector]))
    CALLS["n"] = 0
    return {"name": "fake_featured", "num_grasps": 64}


def test_stream_detections_and_features_are_cached_by_detector(data_root, featured):
    from tz_gnn.stream_windows import StreamWindows

    first = StreamWindows(length=3, grasps=16, frames=4, detector=featured).window(np.random.default_rng(0))
    assert CALLS["n"] == 4  # the whole sequence is detected once
    for f in first:
        assert f.seed_features.shape == (16, 8) and f.global_feature.shape == (8,)
        assert np.allclose(f.seed_features[:, :3], f.grasp_t, atol=1e-6)  # each feature stays with its grasp
    files = list((data_root / "gnn_features").rglob("stream_*.npz"))
    assert len(files) == 1
    again = StreamWindows(length=3, grasps=16, frames=4, detector=featured).window(np.random.default_rng(0))
    assert CALLS["n"] == 4  # read from the cache
    assert all(np.array_equal(a.grasp_t, b.grasp_t) and np.array_equal(a.seed_features, b.seed_features)
               for a, b in zip(first, again))
    StreamWindows(length=3, grasps=16, frames=4, detector={**featured, "num_grasps": 32}).window(np.random.default_rng(0))
    assert CALLS["n"] == 8 and len(list((data_root / "gnn_features").rglob("stream_*.npz"))) == 2  # another key


@pytest.mark.slow
def test_a_short_stretch_on_detector_features_trains_and_tracks_with_them(tmp_path, data_root, featured, tiny):
    """tracker.inputs.features=detector: the model trains on the cached features with no encoder pass, and the
    tracker built from the checkpoint takes its seed and global parts from the detector's Detections."""
    from tracking_zoo.config import build
    from tz_gnn import GnnTracker, TrackerConfig
    from tz_gnn.synth import WindowGenerator

    from .conftest import as_frames

    model = {**asdict(tiny), "detector_feature_dim": 8}
    cfg = OmegaConf.create({
        "tracker": {"name": "gnn", "inputs": {"features": "detector"}, "model": model},
        "train": {"data": "moving_synth", "detector": featured, "stream_frames": 4, "out": str(tmp_path / "ck" / "gnn.pt"),
                  "work_dir": str(tmp_path / "work"), "steps": 2, "targets": 4, "grasps_per_frame": 16,
                  "val_windows": 1, "val_every": 1000, "log_every": 1, "refine_after": 1, "device": "cpu"},
    })
    path = GnnTracker.train(cfg)
    assert path.is_file()
    det = build("detector", OmegaConf.create(featured))
    frames, _ = as_frames(WindowGenerator(3, 16).window(np.random.default_rng(3)))
    dets = [det.detect(f) for f in frames]
    trk = GnnTracker(TrackerConfig(checkpoint=str(path), model=type(tiny)(**model), pipeline="pick").with_options(
        {"inputs.features": "detector", "pick.lost_threshold": -1e9}))
    trk.reset(frames[0], dets[0], dets[0].grasps[:3].with_columns(track_ids=np.arange(3)))
    assert sorted(trk.update(frames[1], dets[1]).track_ids.tolist()) == [0, 1, 2]
    with pytest.raises(tz.errors.InputError, match="seed_features"):
        trk.update(frames[2], tz.Detections(dets[2].grasps))  # a detector without features


def test_a_pool_draws_windows_from_its_sequences_detected_once(data_root, featured):
    """train.sequences: windows come from sequences 0 .. N-1 only, each detected once per process; fill()
    detects a pool ahead (what ``python -m tz_gnn.prefill`` runs) so a training process reads the cache."""
    from tz_gnn.stream_windows import StreamWindows

    filler = StreamWindows(length=3, grasps=16, frames=4, detector=featured, pool=2)
    assert filler.fill([0, 1]) == 2 and CALLS["n"] == 8
    assert filler.fill([0, 1]) == 0 and CALLS["n"] == 8  # already cached
    names = sorted(p.stem for p in (data_root / "gnn_features").rglob("stream_*.npz"))
    assert names == ["stream_0000000000", "stream_0000000001"]
    sw = StreamWindows(length=3, grasps=16, frames=4, detector=featured, pool=2)
    rng = np.random.default_rng(0)
    windows = [sw.window(rng) for _ in range(12)]  # 2 windows a sequence (frames / 2): 6 sequence draws
    assert CALLS["n"] == 8  # every one from the cache (and the memory after that)
    assert len(windows) == 12 and all(len(w) == 3 for w in windows)
    with pytest.raises(ValueError, match="augment"):
        StreamWindows(length=3, frames=4, detector=featured, pool=2, augment=1.0)


def test_prefill_fills_its_part_of_the_pool(data_root, featured):
    from tz_gnn.prefill import prefill

    from tracking_zoo.errors import ConfigError

    cfg = OmegaConf.create({"tracker": {"name": "gnn"},
                            "train": {"data": "moving_synth", "detector": featured, "stream_frames": 4, "sequences": 3,
                                      "val_windows": 1}})
    assert prefill(cfg, part=1, parts=2) == 1  # sequence 1 only, no validation sequence
    assert [p.stem for p in (data_root / "gnn_features").rglob("stream_*.npz")] == ["stream_0000000001"]
    assert prefill(cfg, part=0, parts=2) == 2  # sequences 0 and 2, and the validation stream's first
    assert len(list((data_root / "gnn_features").rglob("stream_*.npz"))) == 4
    with pytest.raises(ConfigError, match="train.sequences"):
        prefill(OmegaConf.merge(cfg, {"train": {"sequences": 0}}))
