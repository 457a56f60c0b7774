"""The rules every plugin keeps, parametrized over the plugins the registry loaded.

Shape (all kinds): a registered subclass of its interface with a ``name``, a sheet docstring, a
dataclass ``Config`` whose defaults alone are valid, ``summary_keys`` naming ``Config`` fields, and
packaged defaults (when it ships them) that compose and validate. Behaviour, on the synthetic box
scene of :mod:`tracking_zoo.testing.scene`: a detector returns at most M grasps best first; a
tracker answers with a subset of the targets' track ids and gives the same answers after a second
``reset`` (the runner's warm-up call); a dataset names its splits.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tracking_zoo import registry
from tracking_zoo.config import compose, packaged_defaults
from tracking_zoo.errors import InputError
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.interfaces import Detections
from tracking_zoo.paths import project_root
from tracking_zoo.testing.scene import box_frame, box_grasps

#: Config fields every plugin of a kind must have.
KIND_FIELDS = {"detector": {"num_grasps"}, "executor": {"episodes"}, "tracker": set(), "dataset": set()}


def _plugins(*kinds: str) -> list[registry.PluginInfo]:
    return [info for kind in (kinds or tuple(registry.KINDS)) for info in registry.available(kind).values()]


def _id(info: registry.PluginInfo) -> str:
    return f"{info.kind}:{info.name}"


def _fields(info: registry.PluginInfo) -> set[str]:
    return {f.name for f in dataclasses.fields(info.cls.Config)}


@pytest.mark.parametrize("info", _plugins(), ids=_id)
def test_shape(info):
    cls = info.cls
    assert cls.__doc__ and cls.__doc__.strip(), f"{info.name}: the class needs a sheet docstring"
    assert dataclasses.is_dataclass(cls.Config())  # the defaults alone are a valid config
    assert KIND_FIELDS[info.kind] <= _fields(info), f"{info.name}: Config lacks {KIND_FIELDS[info.kind] - _fields(info)}"
    assert info.distribution and info.version, f"{info.name}: unknown distribution or version"


@pytest.mark.parametrize("info", _plugins(), ids=_id)
def test_summary_keys_are_config_fields(info):
    keys = info.cls.summary_keys
    if keys is not None:
        assert isinstance(keys, tuple) and set(keys) <= _fields(info), f"{info.name}: summary_keys {keys}"


@pytest.mark.parametrize("info", _plugins(), ids=_id)
def test_packaged_defaults_compose(info):
    path = packaged_defaults(info.kind, info.name)
    if path is None:
        pytest.skip(f"{info.name} ships no defaults file")
    cfg = compose(path)
    assert cfg[info.kind].name == info.name
    twin = project_root() / "configs" / info.kind / f"{info.name}.yaml"
    assert not twin.is_file(), f"{info.name}: defaults in its package and in {twin}; keep one"


@pytest.mark.parametrize("info", _plugins("detector"), ids=_id)
def test_detector_returns_at_most_m_grasps_best_first(info):
    det = info.cls(info.cls.Config(**{"num_grasps": 32}))
    if getattr(det, "reads_truth", False):
        # a detector made from ground truth (public detections) has no bare-cloud output: it must say so
        # clearly, and offer the runner's truth path (tracking_zoo.eval.runner.detector_call)
        assert callable(getattr(det, "detect_from_truth", None)), "reads_truth needs detect_from_truth(frame, truth, objects)"
        with pytest.raises(InputError, match="ground truth"):
            det.detect(box_frame())
        return
    out = det.detect(box_frame())
    assert isinstance(out, Detections) and isinstance(out.grasps, GraspGroup)
    assert len(out.grasps) <= 32
    assert np.all(np.diff(out.grasps.scores) <= 1e-9), "grasps must be sorted by descending score"
    if out.seed_features is not None:
        assert len(out.seed_features) == len(out.grasps)


@pytest.mark.parametrize("info", _plugins("tracker"), ids=_id)
def test_tracker_answers_for_its_targets_and_reset_starts_afresh(info):
    shifts = [np.zeros(3), np.array([0.004, 0.0, 0.0]), np.array([0.008, 0.002, 0.0])]
    frames = [box_frame(s, index=j) for j, s in enumerate(shifts)]
    dets = [Detections(box_grasps(s, count=6).with_columns(scores=np.linspace(1.0, 0.5, 6))) for s in shifts]
    targets = box_grasps(count=3)

    def run(tracker) -> list[np.ndarray]:
        tracker.reset(frames[0], dets[0], targets)
        answers = []
        for frame, det in zip(frames[1:], dets[1:]):
            out = tracker.update(frame, det)
            assert isinstance(out, GraspGroup), f"update returned {type(out).__name__}"
            assert set(out.track_ids.tolist()) <= set(targets.track_ids.tolist())
            assert len(set(out.track_ids.tolist())) == len(out), "one grasp per tracked target"
            answers.append(np.c_[out.track_ids, out.array])
        return answers

    tracker = info.cls(info.cls.Config())
    first = run(tracker)
    again = run(tracker)  # the runner's untimed warm-up reset comes before the timed one
    for a, b in zip(first, again):
        np.testing.assert_allclose(a, b, atol=1e-6, err_msg="a second reset must start afresh")


@pytest.mark.parametrize("info", _plugins("dataset"), ids=_id)
def test_dataset_names_its_splits(info):
    splits = info.cls(info.cls.Config()).splits()
    assert splits and all(isinstance(s, str) and s for s in splits)
