"""The declared training interfaces: trainable plugins (TrainConfig + train) and a dataset's training stream."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import tracking_zoo as tz
from fakes import HoldTracker, make_plugin_module
from tracking_zoo import registry
from tracking_zoo.cli import main
from tracking_zoo.errors import PluginError
from tracking_zoo.interfaces import TrainingSequence, TrainingStream, TrainingTruth


@dataclass
class CountTrain:
    steps: int = 1


class TrainableTracker(HoldTracker):
    """HoldTracker with a training entry point that writes the steps it was asked for."""

    name = "fake_trainable"
    TrainConfig = CountTrain

    @classmethod
    def train(cls, config) -> Path:
        out = Path.cwd() / "steps.txt"
        out.write_text(str(config.train.steps))
        return out


class HalfTrainable(HoldTracker):
    name = "fake_half_trainable"
    TrainConfig = CountTrain


class NoSchema(HoldTracker):
    name = "fake_no_schema"

    @classmethod
    def train(cls, config) -> Path:
        return Path("nowhere")


class EmptyDataset(tz.Dataset):
    name = "fake_empty_dataset"

    @dataclass
    class Config:
        pass

    def splits(self):
        return ["val"]

    def prepare(self, split, progress=True):
        return Path(".")

    def sequences(self, split):
        return []


def _write_experiment(tmp_path: Path, tracker: str, train: str) -> Path:
    path = tmp_path / "train.yaml"
    path.write_text(f"tracker:\n  name: {tracker}\ntrain:\n{train}\n")
    return path


def test_tz_train_validates_the_train_block_then_calls_train(tmp_path, register_plugin, capsys, monkeypatch):
    register_plugin(make_plugin_module("tests-trainable", register_trackers=[TrainableTracker]))
    path = _write_experiment(tmp_path, "fake_trainable", "  steps: 7")
    monkeypatch.chdir(tmp_path)
    assert main(["train", "tracker", str(path)]) == 0
    assert (tmp_path / "steps.txt").read_text() == "7"
    assert capsys.readouterr().out.strip() == str(tmp_path / "steps.txt")
    bad = _write_experiment(tmp_path, "fake_trainable", "  stpes: 7")
    (tmp_path / "steps.txt").unlink()
    assert main(["train", "tracker", str(bad)]) == 2
    assert "unknown key 'train.stpes'" in capsys.readouterr().err and not (tmp_path / "steps.txt").exists()


def test_tz_train_refuses_a_plugin_that_declares_no_training(tmp_path, fake_plugins, capsys):
    path = _write_experiment(tmp_path, "fake_hold", "  steps: 1")
    assert main(["train", "tracker", str(path)]) == 2
    assert "tracker 'fake_hold' cannot be trained" in capsys.readouterr().err


@pytest.mark.parametrize("cls, missing", [(HalfTrainable, "a train classmethod"), (NoSchema, "TrainConfig")])
def test_the_registry_refuses_half_a_training_interface(register_plugin, cls, missing):
    register_plugin(make_plugin_module("tests-half", register_trackers=[cls]))
    with pytest.raises(PluginError, match=f"'{cls.name}' declares .* but not {missing}"):
        registry.available("tracker")


def test_the_base_train_names_the_plugin():
    with pytest.raises(PluginError, match="'fake_hold' cannot be trained"):
        HoldTracker.train(None)


def test_a_dataset_without_a_training_stream_says_so_by_name():
    ds = EmptyDataset()
    for call in (lambda: ds.training_sequence(TrainingStream(), 0), lambda: ds.training_key(TrainingStream())):
        with pytest.raises(PluginError, match="dataset 'fake_empty_dataset' offers no training stream"):
            call()


def test_a_training_sequence_frame_carries_the_observation_alone():
    T, N = 2, 5
    rng = np.random.default_rng(0)
    truth = TrainingTruth(object_ids=np.array([1]), object_names=["box"], object_poses=np.tile(np.eye(4), (T, 1, 1, 1)),
                          point_object_ids=np.ones((T, N), np.uint8))
    seq = TrainingSequence(index=3, points=rng.normal(size=(T, N, 3)), colors=np.full((T, N, 3), 255, np.uint8),
                           timestamps=np.array([0.0, 0.1]), camera_poses=np.tile(np.eye(4), (T, 1, 1)),
                           intrinsics=np.eye(3), image_size=(64, 48), truth=truth)
    f = seq.frame(1)
    assert isinstance(f, tz.Frame) and len(seq) == T and f.index == 1 and f.timestamp == 0.1
    assert f.points.dtype == np.float32 and np.allclose(f.points, seq.points[1]) and np.all(f.colors == 1.0)
    assert not any(hasattr(f, k) for k in ("truth", "object_poses", "point_object_ids"))


def test_graspnet1b_says_it_offers_no_training_stream():
    ds = registry.get("dataset", "graspnet1b")()
    with pytest.raises(PluginError, match="dataset 'graspnet1b' offers no training stream"):
        ds.training_sequence(TrainingStream(), 0)
