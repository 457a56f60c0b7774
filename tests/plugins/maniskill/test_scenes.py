"""Scene lists of the Tables 3-4 analogue."""

import numpy as np

from tz_maniskill.scenes import scene_list, tray_offsets


def test_library_set_gives_one_object_per_family_and_similar_or_identical_triples():
    from tracking_zoo.objects.library import load_object_set

    models = load_object_set("seen")
    scenes = scene_list(models, "all", num_single=8, num_multi=6)
    single = [s for s in scenes if s.kind == "single"]
    multi = [s for s in scenes if s.kind == "multi"]
    assert len(single) == 8 and len(multi) == 6
    assert len({models[s.objects[0]].family for s in single}) == 8
    for s in multi:
        fams = {models[i].family for i in s.objects}
        assert len(s.objects) == 3 and len(fams) == 1  # identical or similar (same family)
    assert sum(len(set(s.objects)) == 1 for s in multi) == 3
    assert len({s.name for s in scenes}) == len(scenes)


def test_kind_filters_and_offsets_do_not_overlap():
    from tz_maniskill.assets import primitive_models

    models = primitive_models()
    assert all(s.kind == "single" for s in scene_list(models, "single", 8, 6))
    assert len(scene_list(models, "multi", 8, 6)) == 6
    off = tray_offsets(3, np.random.default_rng(0))
    d = np.linalg.norm(off[:, None, :2] - off[None, :, :2], axis=-1)
    assert d[np.triu_indices(3, 1)].min() > 0.14
