"""How many usable meshes a split's scenes need, and the refusal below that."""

from __future__ import annotations

import pytest
import trimesh

from tracking_zoo.errors import DataError
from tz_moving_synth.objects_io import models_by_name, objects_needed


def test_objects_needed_by_scene_type():
    assert objects_needed({"scene_type": "mixed", "min_objects": 3}) == 3
    assert objects_needed({"scene_type": "identical", "min_objects": 2}) == 1


def test_a_folder_below_the_splits_need_is_refused(tmp_path):
    trimesh.creation.box(extents=(0.05, 0.04, 0.03)).export(tmp_path / "a.stl")
    trimesh.creation.box(extents=(0.03, 0.04, 0.05)).export(tmp_path / "b.stl")
    assert sorted(models_by_name(str(tmp_path), objects_needed({"scene_type": "mixed", "min_objects": 2}))) == ["a", "b"]
    with pytest.raises(DataError, match=r"only 2 of 2 meshes are usable, and the split needs at least 3"):
        models_by_name(str(tmp_path), objects_needed({"scene_type": "mixed", "min_objects": 3}))
