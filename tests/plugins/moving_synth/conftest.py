"""A tiny moving_synth split (2 sequences x 4 frames, 160x90, 3000 points) on three test meshes."""

from __future__ import annotations

import numpy as np
import pytest


def write_meshes(folder):
    """Three small graspable meshes (metres) as .stl / .obj files."""
    import trimesh

    folder.mkdir(parents=True, exist_ok=True)
    trimesh.creation.box((0.05, 0.04, 0.07)).export(folder / "box.stl")
    trimesh.creation.cylinder(radius=0.025, height=0.08, sections=24).export(folder / "can.obj")
    trimesh.creation.box((0.12, 0.03, 0.04)).export(folder / "bar.stl")
    return folder


def tiny_config(mesh_folder, **split):
    """A Config with one split 'tiny' on the test meshes."""
    from tz_moving_synth import Config, SplitConfig

    sc = {"objects": str(mesh_folder), "sequences": 2, "frames": 4, "min_objects": 2, "max_objects": 3} | split
    return Config(width=160, height=90, num_points=3000, annotation_points=40, annotation_views=40,
                  splits={"tiny": SplitConfig(**sc)})


@pytest.fixture(scope="session")
def tiny_split(tmp_path_factory):
    """(dataset, folder) of the generated tiny split, shared by the tests of this folder."""
    from tz_moving_synth import MovingSynthDataset

    root = tmp_path_factory.mktemp("ms-data")
    meshes = write_meshes(root / "meshes")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TRACKING_ZOO_DATA", str(root / "data"))
        ds = MovingSynthDataset(tiny_config(meshes))
        folder = ds.prepare("tiny", progress=False)
        seqs = ds.sequences("tiny")
        yield ds, folder, seqs, meshes


def models_of(mesh_folder):
    from tracking_zoo.objects.library import load_object_set

    return {m.name: m for m in load_object_set(str(mesh_folder))}


def world_poses(seq):
    """(T, K, 4, 4) world-from-object of a stored sequence."""
    cameras = np.stack([f.camera_pose for f in seq.frames()])  # world-from-camera
    objects = np.stack([ft.object_poses for ft in seq.truth().frames])  # camera-from-object
    return np.einsum("tij,tkjl->tkil", cameras, objects)


@pytest.fixture
def helpers():
    """The helper functions of this conftest (write_meshes, tiny_config, models_of, world_poses)."""
    import types

    return types.SimpleNamespace(write_meshes=write_meshes, tiny_config=tiny_config, models_of=models_of, world_poses=world_poses)
