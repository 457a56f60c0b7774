"""The training stream (Dataset.training_sequence / training_key): reproducible sequences with exact truth."""

from __future__ import annotations

import numpy as np
import pytest

from tracking_zoo.interfaces import TrainingStream


@pytest.fixture(scope="module")
def stream_dataset(tmp_path_factory):
    """(dataset, stream) on the three test meshes: 3-frame sequences of 160x90, 3000 points."""
    from tz_moving_synth import MovingSynthDataset

    from .conftest import tiny_config, write_meshes

    meshes = write_meshes(tmp_path_factory.mktemp("ms-train") / "meshes")
    return MovingSynthDataset(tiny_config(meshes)), TrainingStream(objects=str(meshes), frames=3, seed=0)


def test_a_stream_gives_the_same_sequence_for_an_index_and_others_elsewhere(stream_dataset):
    from dataclasses import replace

    ds, stream = stream_dataset
    a, again, b = ds.training_sequence(stream, 0), ds.training_sequence(stream, 0), ds.training_sequence(stream, 1)
    other = ds.training_sequence(replace(stream, name="elsewhere"), 0)
    T, N = 3, 3000
    K = len(a.truth.object_ids)
    assert a.points.shape == (T, N, 3) and a.points.dtype == np.float64 and a.colors.dtype == np.uint8
    assert a.truth.object_poses.shape == (T, K, 4, 4) and a.truth.point_object_ids.shape == (T, N)
    assert len(a.truth.object_names) == K and a.image_size == (160, 90) and len(a) == T
    assert np.array_equal(a.points, again.points) and np.array_equal(a.truth.object_poses, again.truth.object_poses)
    assert not np.allclose(a.points, b.points) and not np.allclose(a.points, other.points)
    assert set(np.unique(a.truth.point_object_ids)) <= {0, *a.truth.object_ids.tolist()}


def test_training_points_lie_on_their_objects_at_their_true_poses(stream_dataset, helpers):
    import trimesh

    ds, stream = stream_dataset
    seq = ds.training_sequence(stream, 0)
    models = helpers.models_of(stream.objects)
    checked = 0
    for i in range(len(seq)):
        for k, oid in enumerate(seq.truth.object_ids):
            sel = seq.truth.point_object_ids[i] == oid
            if sel.sum() < 5:
                continue
            T = seq.truth.object_poses[i, k]
            local = (seq.points[i, sel] - T[:3, 3]) @ T[:3, :3]
            mesh = models[seq.truth.object_names[k]].mesh
            assert np.median(np.abs(trimesh.proximity.signed_distance(mesh, local[:100]))) < 0.006
            checked += 1
    assert checked >= 2


def test_the_training_key_names_what_the_sequences_depend_on(stream_dataset):
    from dataclasses import replace

    from tz_moving_synth import MovingSynthDataset

    ds, stream = stream_dataset
    key = ds.training_key(stream)
    assert key == MovingSynthDataset(ds.cfg).training_key(stream) and "generator" in key
    assert key["config"]["splits"] == {stream.name: {**key["config"]["splits"][stream.name], "objects": stream.objects,
                                                      "frames": 3}}
    assert ds.training_key(replace(stream, frames=4)) != key and ds.training_key(replace(stream, seed=1)) != key
    assert MovingSynthDataset(replace(ds.cfg, num_points=2000)).training_key(stream) != key
