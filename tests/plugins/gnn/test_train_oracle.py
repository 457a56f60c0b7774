"""Training on the oracle's public detections: the stream hands each frame's truth to the oracle as the
runner does, the windows carry its detections, and the manifest says the detector read ground truth."""

from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np
import pytest
from omegaconf import OmegaConf

#: A coarse label lattice, so that the oracle labels the training objects in moments (cached apart).
ORACLE = {"name": "oracle", "preset": "clean", "num_grasps": 1024, "annotation_points": 40, "annotation_views": 40}


def _oracle_on_sequence(seq):
    """The oracle's grasp centres (n, 3) per frame of a training sequence, its truth given frame by frame."""
    from tracking_zoo import FrameTruth, GraspGroup
    from tracking_zoo.config import build
    from tracking_zoo.objects.library import load_object_set

    det = build("detector", OmegaConf.create(ORACLE))
    infos = {m.name: m.info() for m in load_object_set("train")}
    objects = {int(o): infos[n] for o, n in zip(seq.truth.object_ids, seq.truth.object_names)}
    out = []
    for i in range(len(seq)):
        truth = FrameTruth(seq.truth.object_ids, seq.truth.object_poses[i], seq.truth.point_object_ids[i],
                           GraspGroup.empty(), np.zeros(0, bool))
        out.append(det.detect_from_truth(seq.frame(i), truth, objects).grasps.translations)
    return out


def test_stream_windows_carry_the_oracles_detections_of_each_frame(data_root):
    from tz_gnn.stream_windows import StreamWindows, training_dataset

    sw = StreamWindows(length=3, grasps=32, frames=4, detector=ORACLE, pool=1)  # pool 1: sequence 0
    windows = [sw.window(np.random.default_rng(0)) for _ in range(2)]
    seq = training_dataset().training_sequence(sw.stream, 0)
    expected = _oracle_on_sequence(seq)
    for f in (f for w in windows for f in w):
        i = next(i for i in range(len(seq)) if np.allclose(f.points, seq.points[i], atol=1e-6))
        d = np.linalg.norm(f.grasp_t[:, None] - expected[i][None], axis=-1).min(1)
        assert np.all(d < 1e-9)  # every grasp is one the oracle gives on that frame's truth
        assert np.all(f.grasp_obj > 0)  # clean public detections: every grasp on an object


@pytest.mark.slow
def test_a_stretch_on_oracle_detections_names_the_oracle_in_its_manifest(tmp_path, data_root, tiny):
    from tz_gnn import GnnTracker

    cfg = OmegaConf.create({
        "tracker": {"name": "gnn", "model": asdict(tiny)},
        "train": {"data": "moving_synth", "detector": ORACLE, "stream_frames": 4, "out": str(tmp_path / "ck" / "gnn.pt"),
                  "work_dir": str(tmp_path / "work"), "steps": 1, "targets": 4, "grasps_per_frame": 16,
                  "val_windows": 1, "val_every": 1000, "log_every": 1, "refine_after": 1, "device": "cpu"},
    })
    path = GnnTracker.train(cfg)
    m = json.loads((path.parent / "manifest.json").read_text())
    assert "oracle (READS GROUND TRUTH" in m["data"]["source"]
    assert m["data"]["phases"][-1]["detector"].startswith("oracle (READS GROUND TRUTH")
    assert m["steps"] == 1 and m["config"]["train"]["detector"]["name"] == "oracle"
