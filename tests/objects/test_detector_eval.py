"""AP computation on hand-made cases, and the detector_eval experiment on a tiny fake dataset."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

import tracking_zoo as tz
from tracking_zoo.geometry import invert_pose, make_pose
from tracking_zoo.objects.detector_eval import TOP_K, precision_at_k, run_detector_eval, select_for_eval
from tracking_zoo.objects.render import render_cloud
from tracking_zoo.runs import RunDir

from fakes import make_plugin_module

from .scenes import K, SIZE, table_scene


def test_precision_at_k_by_hand():
    mu = np.array([0.2, -1.0, 0.6, 1.0, 0.4])  # sorted by predicted score
    p = precision_at_k(mu, mus=(0.4, 0.8), top_k=6)
    # mu <= 0.4: hits at ranks 1 and 5
    assert p[:, 0].tolist() == pytest.approx([1, 1 / 2, 1 / 3, 1 / 4, 2 / 5, 2 / 6])
    # mu <= 0.8: hits at ranks 1, 3 and 5; beyond the 5 grasps the denominator keeps growing
    assert p[:, 1].tolist() == pytest.approx([1, 1 / 2, 2 / 3, 2 / 4, 3 / 5, 3 / 6])
    assert precision_at_k(np.array([]), top_k=TOP_K).shape == (TOP_K, 6)
    assert precision_at_k(np.array([]), top_k=TOP_K).max() == 0
    # all good: AP = 1 only with at least TOP_K grasps
    assert precision_at_k(np.full(TOP_K, 0.2)).mean() == pytest.approx(1.0)
    assert precision_at_k(np.full(10, 0.2))[:, 0].mean() == pytest.approx(np.mean([min(10, k) / k for k in range(1, 51)]))


def test_selection_keeps_ten_per_object_and_sorts():
    objs, poses, cam, cam_poses, _, _ = table_scene(gap=0.12)
    infos = {1: objs[0].info(), 2: objs[1].info()}
    # 30 grasps 4 cm apart on a line going away from object 1 (-x), 5 going away from object 2 (+x)
    t1 = poses[0][:3, 3] + np.c_[-0.04 * np.arange(30), np.zeros(30), np.full(30, 0.02)]
    t2 = poses[1][:3, 3] + np.c_[0.04 * np.arange(5), np.zeros(5), np.full(5, 0.02)]
    rng = np.random.default_rng(0)
    scores = rng.permutation(35) / 35.0
    g = tz.GraspGroup.from_parts(np.repeat(np.eye(3)[None], 35, 0), np.concatenate([t1, t2]), scores=scores, widths=0.3)
    sel = select_for_eval(g.transform(invert_pose(cam)), infos, cam_poses)
    assert len(sel) == 15  # the 10 best of object 1's 30 and all 5 of object 2
    assert np.all(np.diff(sel.scores) <= 0)
    assert np.allclose(sel.widths, 0.1)  # clamped
    assert set(np.round(sel.scores, 6)) == set(np.round(np.sort(scores[:30])[-10:], 6)) | set(np.round(scores[30:], 6))


@dataclass
class _TinyConfig:
    frames: int = 2


class _TinySequence:
    def __init__(self, split: str, n: int):
        self.name, self.split, self._n = f"{split}-000", split, n
        self.objs, self.poses, self.cam, _, _, _ = table_scene()

    @property
    def num_frames(self) -> int:
        return self._n

    @property
    def references(self):
        return tz.GraspGroup.empty()

    def _world_poses(self, j):
        shift = make_pose(np.eye(3), [0.01 * j, 0.0, 0.0])
        return [shift @ T for T in self.poses]

    def frames(self):
        for j in range(self._n):
            pts, cols, _ = render_cloud(self.objs, self._world_poses(j), self.cam, K, size=SIZE, num_points=6000)
            yield tz.Frame(pts, cols, 0.1 * j, K, self.cam, image_size=SIZE, index=j)

    def truth(self):
        frames = []
        for j in range(self._n):
            cam_from_obj = np.stack([invert_pose(self.cam) @ T for T in self._world_poses(j)])
            frames.append(tz.FrameTruth(np.array([1, 2]), cam_from_obj, np.zeros(0, np.int64),
                                        tz.GraspGroup.empty(), np.zeros(0, bool)))
        return tz.SequenceTruth(frames, {1: self.objs[0].info(), 2: self.objs[1].info()})


class _TinyDataset(tz.Dataset):
    name = "tiny_objects"
    Config = _TinyConfig

    def splits(self):
        return ["tiny"]

    def prepare(self, split, progress=True):
        return Path(".")

    def sequences(self, split):
        return [_TinySequence(split, self.cfg.frames)]


@pytest.fixture
def tiny_dataset(register_plugin):
    register_plugin(make_plugin_module("tests-tiny-objects", register_datasets=[_TinyDataset]))
    return _TinyDataset


def test_run_detector_eval_writes_the_defined_summary(tiny_dataset, tmp_path):
    from tracking_zoo.progress import set_quiet

    set_quiet(True)
    cfg = OmegaConf.create({
        "experiment": "detector_eval_test", "mode": "detector_eval", "seed": 0, "splits": ["tiny"],
        "dataset": {"name": "tiny_objects", "frames": 2},
        "detector": {"name": "antipodal", "num_grasps": 256},
    })
    run = RunDir(tmp_path / "run")
    summary = run_detector_eval(cfg, run)
    set_quiet(False)
    assert set(summary) == {"experiment", "detector", "splits"}
    assert summary["detector"] == "antipodal" and summary["experiment"] == "detector_eval_test"
    split = summary["splits"]["tiny"]
    assert set(split) == {"ap_mu04", "ap_mu08", "detector_ms_per_frame", "frames"}
    assert split["frames"] == 2
    assert 0.0 <= split["ap_mu04"] <= split["ap_mu08"] <= 1.0
    assert split["ap_mu08"] > 0.0  # the analytic detector finds holding grasps on a box and a cylinder
    assert split["detector_ms_per_frame"] > 0
    on_disk = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert on_disk == json.loads(json.dumps(summary))
    rows = (tmp_path / "run" / "detector_eval_frames.csv").read_text().splitlines()
    assert rows[0].startswith("split,sequence,frame") and len(rows) == 3
    details = json.loads((tmp_path / "run" / "detector_eval.json").read_text())
    assert details["splits"]["tiny"]["ap_by_mu"]["0.4"] == pytest.approx(split["ap_mu04"])
