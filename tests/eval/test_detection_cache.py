"""A damaged detection cache file is detected again, with a warning naming it, never trusted."""

from __future__ import annotations

import zipfile

import numpy as np
import pytest

from tracking_zoo.errors import DataWarning
from tracking_zoo.eval.detection_cache import DetectionCache
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.interfaces import Detections

DET = {"name": "fake_detector", "num_grasps": 4}
DATA = {"name": "fake", "splits": {"a": {"sequences": 1}}}


def _stored(tmp_path) -> tuple[DetectionCache, list[Detections]]:
    cache = DetectionCache(DET, DATA, "a", root=tmp_path)
    R = np.repeat(np.eye(3)[None], 4, 0)
    dets = [Detections(GraspGroup.from_parts(R, np.full((4, 3), 0.1 * j)), np.ones((4, 8), np.float32)) for j in range(3)]
    cache.save("s0", dets, [1.0, 2.0, 3.0])
    return cache, dets


def test_round_trip(tmp_path):
    cache, dets = _stored(tmp_path)
    loaded, ms = cache.load("s0", 3)
    assert ms == [1.0, 2.0, 3.0]
    assert all(np.array_equal(a.grasps.array, b.grasps.array) for a, b in zip(loaded, dets))


@pytest.mark.parametrize("member", ["ms.npy", "grasps_1.npy", "features_2.npy"])
def test_flipped_bytes_are_detected_again_with_a_warning(tmp_path, member):
    cache, _ = _stored(tmp_path)
    path = cache.path("s0")
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo(member)
    data = bytearray(path.read_bytes())
    i = info.header_offset + 30 + len(info.filename) + len(info.extra) + info.file_size // 2  # inside the payload
    data[i : i + 16] = bytes(b ^ 0x5A for b in data[i : i + 16])
    path.write_bytes(bytes(data))
    with pytest.warns(DataWarning, match=f"{path.name}: damaged detection cache file"):
        assert cache.load("s0", 3) is None


def test_truncated_file_is_detected_again(tmp_path):
    cache, _ = _stored(tmp_path)
    path = cache.path("s0")
    path.write_bytes(path.read_bytes()[:100])
    with pytest.warns(DataWarning, match=path.name):
        assert cache.load("s0", 3) is None
