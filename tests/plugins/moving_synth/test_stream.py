"""The training stream: windows with consistent (augmented) ground truth, per DataLoader worker."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.slow
def test_stream_windows_keep_points_on_their_objects(helpers, tmp_path, monkeypatch):
    import trimesh

    from tz_moving_synth.stream import StreamSettings, TrainingStream

    monkeypatch.setenv("TRACKING_ZOO_DATA", str(tmp_path / "data"))
    meshes = helpers.write_meshes(tmp_path / "meshes")
    cfg = helpers.tiny_config(meshes)
    stream = TrainingStream(cfg, StreamSettings(objects=str(meshes), window=2, frames=3))
    it = iter(stream)
    sample = next(it)
    assert sample["points"].shape == (2, 3000, 3)
    assert sample["object_poses"].shape == (2, 8, 4, 4)
    models = helpers.models_of(meshes)
    ids = sample["object_ids"].numpy()
    pts = sample["points"].numpy()
    pids = sample["point_object_ids"].numpy()
    poses = sample["object_poses"].numpy()
    # the frame-0 objects' names are needed to check surfaces: regenerate the same sequence's entry
    from tz_moving_synth.generate import generate_sequence

    _, entry = generate_sequence(stream.cfg, "stream", 0, list(models.values()), with_references=False)
    for i in range(2):
        for k, oid in enumerate(ids[ids > 0]):
            sel = pids[i] == oid
            if sel.sum() < 5:
                continue
            T = poses[i, k]
            local = (pts[i, sel] - T[:3, 3]) @ T[:3, :3]
            mesh = models[entry["object_names"][k]].mesh
            d = np.abs(trimesh.proximity.signed_distance(mesh, local[:100]))
            assert np.median(d) < 0.006
    second = next(it)
    assert not np.allclose(second["points"].numpy(), pts)


def test_stream_batches_through_a_dataloader(helpers, tmp_path, monkeypatch):
    from torch.utils.data import DataLoader

    from tz_moving_synth.stream import StreamSettings, TrainingStream

    monkeypatch.setenv("TRACKING_ZOO_DATA", str(tmp_path / "data"))
    meshes = helpers.write_meshes(tmp_path / "meshes")
    cfg = helpers.tiny_config(meshes, frames=3)
    cfg.num_points = 500
    stream = TrainingStream(cfg, StreamSettings(objects=str(meshes), window=3, frames=3, augment=False))
    batch = next(iter(DataLoader(stream, batch_size=2, num_workers=0)))
    assert batch["points"].shape == (2, 3, 500, 3)
    assert batch["object_poses"].shape == (2, 3, 8, 4, 4)
    assert batch["frame_index"].tolist() == [[0, 1, 2], [0, 1, 2]]  # one window per 3-frame sequence
    assert not np.allclose(batch["points"][0].numpy(), batch["points"][1].numpy())  # two sequences
    with pytest.raises(ValueError, match="window"):
        TrainingStream(cfg, StreamSettings(window=4, frames=3))
