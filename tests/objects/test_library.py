"""Object sets: sizes, watertightness, placement, texture, symmetry, splits, mesh folders."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from tracking_zoo.errors import DataError, DataWarning
from tracking_zoo.objects.library import PROCEDURAL_SETS, load_object_set, make_procedural, mesh_hash
from tracking_zoo.objects.shapes import FAMILIES, NOVEL_FAMILIES, TRAIN_FAMILIES

SETS = ("seen", "similar", "novel")


@pytest.fixture(scope="module")
def all_objects():
    return {s: load_object_set(s) for s in SETS}


def test_set_sizes_and_unique_names(all_objects):
    assert len(all_objects["seen"]) >= 20
    assert len(all_objects["similar"]) >= 10
    assert len(all_objects["novel"]) >= 10
    for objs in all_objects.values():
        names = [o.name for o in objs]
        assert len(set(names)) == len(names)


def test_every_object_is_watertight_placed_and_graspable(all_objects):
    for split, objs in all_objects.items():
        for o in objs:
            m = o.mesh
            assert m.is_watertight, f"{split}/{o.name} not watertight"
            assert m.volume > 0, f"{split}/{o.name} inside out"
            lo, hi = m.bounds
            assert abs(lo[2]) < 1e-9, f"{split}/{o.name} does not rest on z = 0"
            assert np.allclose((lo[:2] + hi[:2]) / 2, 0, atol=1e-9), f"{split}/{o.name} not centred"
            assert hi.max() - lo.min() < 0.35, f"{split}/{o.name} too large for metres"
            assert m.extents.min() < 0.09, f"{split}/{o.name} has no dimension a 10 cm gripper can close on"


def test_texture_is_per_vertex_and_not_uniform(all_objects):
    for o in all_objects["seen"]:
        c = o.vertex_colors
        assert c.shape == (len(o.mesh.vertices), 3) and c.dtype == np.float32
        assert c.min() >= 0 and c.max() <= 1
        assert len(np.unique(np.round(c, 3), axis=0)) >= 3, f"{o.name}: texture too uniform"


def test_colors_at_interpolates_vertex_colours(box):
    faces = np.array([0, 5])
    bary = np.array([[1.0, 0, 0], [0.2, 0.3, 0.5]])
    got = box.colors_at(faces, bary)
    f = np.asarray(box.mesh.faces)
    assert np.allclose(got[0], box.vertex_colors[f[0, 0]])
    assert np.allclose(got[1], bary[1] @ box.vertex_colors[f[5]], atol=1e-6)


def _surface_distance(mesh, pts):
    _, dist, _ = trimesh.proximity.closest_point(mesh, pts)
    return dist


def test_symmetry_records_map_the_shape_onto_itself(all_objects):
    rng = np.random.default_rng(0)
    checked = 0
    for o in all_objects["seen"][::2] + all_objects["novel"][::3]:
        if o.symmetry.kind == "none":
            continue
        pts, _ = trimesh.sample.sample_surface(o.mesh, 200, seed=3)
        group = o.symmetry.group(revolution_steps=8)
        for T in group[rng.choice(len(group), size=min(3, len(group)), replace=False)]:
            moved = pts @ T[:3, :3].T + T[:3, 3]
            # tolerance: the facetting of revolved shapes (48-64 sections) and subdivision
            assert _surface_distance(o.mesh, moved).max() < 2e-3, f"{o.name}: symmetry transform moves the shape"
        checked += 1
    assert checked >= 5


def test_asymmetric_families_are_not_symmetric_under_a_half_turn(all_objects):
    mug = next(o for o in all_objects["seen"] if o.family == "mug")
    assert mug.symmetry.kind == "none"
    pts, _ = trimesh.sample.sample_surface(mug.mesh, 300, seed=4)
    c = (mug.mesh.bounds[0] + mug.mesh.bounds[1]) / 2
    Rz = np.diag([-1.0, -1.0, 1.0])
    moved = (pts - c) @ Rz.T + c
    assert _surface_distance(mug.mesh, moved).max() > 0.01  # the handle goes to the other side


def test_splits_follow_graspnet(all_objects):
    seen_fams = {o.family for o in all_objects["seen"]}
    assert seen_fams == set(TRAIN_FAMILIES)
    assert {o.family for o in all_objects["similar"]} <= set(TRAIN_FAMILIES)
    assert {o.family for o in all_objects["novel"]}.isdisjoint(TRAIN_FAMILIES)
    assert {o.family for o in all_objects["novel"]} == set(NOVEL_FAMILIES)
    # every `similar` box leaves the training box in at least one parameter
    for name in TRAIN_FAMILIES:
        fam = FAMILIES[name]
        assert any(
            hi <= fam.seen[k][0] or lo >= fam.seen[k][1] for k, (lo, hi) in fam.similar.items()
        ), f"{name}: similar ranges overlap the training ranges"
    assert PROCEDURAL_SETS["train"][0] != PROCEDURAL_SETS["seen"][0]  # another seed than `seen`


def test_deterministic_from_the_seed(box):
    again = make_procedural("box", {"sx": 0.04, "sy": 0.06, "sz": 0.03}, "box_test", texture_seed=1)
    assert mesh_hash(again) == mesh_hash(box)
    assert np.array_equal(again.vertex_colors, box.vertex_colors)


def test_info_carries_mesh_and_symmetry(box):
    info = box.info()
    assert info.name == "box_test" and info.vertices.shape[1] == 3 and info.faces.shape[1] == 3
    assert info.symmetry.kind == "discrete" and len(info.symmetry.transforms) == 4


# -- folders of meshes -------------------------------------------------------
def test_folder_of_meshes_loads_and_repairs(tmp_path):
    trimesh.creation.box(extents=(0.05, 0.04, 0.03)).export(tmp_path / "good_box.stl")
    holed = trimesh.creation.box(extents=(0.03, 0.03, 0.06))
    holed = trimesh.Trimesh(holed.vertices, holed.faces[1:], process=False)  # one triangle missing
    assert not holed.is_watertight
    holed.export(tmp_path / "holed.obj")
    objs = load_object_set(str(tmp_path))
    assert [o.name for o in objs] == ["good_box", "holed"]
    for o in objs:
        assert o.mesh.is_watertight and abs(o.mesh.bounds[0, 2]) < 1e-9


def _open_sheet() -> trimesh.Trimesh:
    """A surface with no inside: nothing can repair it."""
    return trimesh.Trimesh(
        [[0, 0, 0], [0.05, 0, 0], [0, 0.05, 0], [0.05, 0.05, 0.01], [0.1, 0.0, 0.02]],
        [[0, 1, 2], [1, 3, 2], [1, 4, 3]], process=False,
    )


def _imperfect_folder(folder):
    """A folder as a user might bring it: a good box, a sphere with a hole wider than trimesh fills,
    two boxes sharing only an edge (non-manifold) and an open sheet."""
    trimesh.creation.box(extents=(0.05, 0.04, 0.03)).export(folder / "good_box.stl")
    sphere = trimesh.creation.icosphere(3, radius=0.03)
    holed = trimesh.Trimesh(sphere.vertices, sphere.faces[sphere.triangles_center[:, 2] < 0.0295], process=False)
    holed.export(folder / "holed_sphere.ply")
    a = trimesh.creation.box(extents=(0.04, 0.04, 0.04))
    b = trimesh.creation.box(extents=(0.04, 0.04, 0.04))
    b.apply_translation([0.04, 0.04, 0.0])
    bowtie = trimesh.util.concatenate([a, b])
    bowtie.merge_vertices()
    bowtie.export(folder / "edge_touching_boxes.obj")
    _open_sheet().export(folder / "open_sheet.ply")
    return {"holed": holed, "bowtie": bowtie}


def test_imperfect_folder_is_repaired_and_the_broken_mesh_skipped_with_one_warning(tmp_path):
    made = _imperfect_folder(tmp_path)
    assert not made["holed"].is_watertight and not made["bowtie"].is_watertight
    with pytest.warns(DataWarning) as caught:
        objs = load_object_set(str(tmp_path), min_objects=3)
    messages = [str(w.message) for w in caught if issubclass(w.category, DataWarning)]
    assert len(messages) == 1
    assert "open_sheet.ply" in messages[0] and "no inside" in messages[0]
    assert "holed_sphere" not in messages[0] and "edge_touching_boxes" not in messages[0]
    by_name = {o.name: o for o in objs}
    assert sorted(by_name) == ["edge_touching_boxes", "good_box", "holed_sphere"]
    for o in objs:
        assert o.mesh.is_watertight and o.mesh.volume > 0 and abs(o.mesh.bounds[0, 2]) < 1e-9
    # The remesh keeps the scale: extents within a few mm, volume within 10 %.
    assert np.allclose(by_name["holed_sphere"].mesh.extents, made["holed"].extents, atol=0.004)
    assert by_name["holed_sphere"].mesh.volume == pytest.approx(4 / 3 * np.pi * 0.03**3, rel=0.1)
    assert np.allclose(by_name["edge_touching_boxes"].mesh.extents, made["bowtie"].extents, atol=0.004)
    assert by_name["edge_touching_boxes"].mesh.volume == pytest.approx(2 * 0.04**3, rel=0.1)


def test_folder_with_too_few_usable_meshes_is_refused_naming_them(tmp_path):
    _imperfect_folder(tmp_path)
    with pytest.raises(DataError, match=r"only 3 of 4 meshes are usable.*at least 4.*open_sheet.ply: "):
        load_object_set(str(tmp_path), min_objects=4)


def test_folder_rejects_unrepairable_mesh_naming_it(tmp_path):
    _open_sheet().export(tmp_path / "open_sheet.ply")
    with pytest.raises(DataError, match="open_sheet.ply"):
        load_object_set(str(tmp_path))


def test_folder_errors(tmp_path):
    with pytest.raises(DataError, match="no mesh files"):
        load_object_set(str(tmp_path))
    with pytest.raises(DataError, match="neither"):
        load_object_set(str(tmp_path / "missing"))
    trimesh.creation.box(extents=(50.0, 40.0, 30.0)).export(tmp_path / "millimetres.stl")
    with pytest.raises(DataError, match="millimetres.stl"):
        load_object_set(str(tmp_path))
