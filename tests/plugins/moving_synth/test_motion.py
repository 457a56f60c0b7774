"""Motion: speeds in range, still objects still, no interpenetration, nothing below the table."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def test_motion_of_generated_sequences(tiny_split, helpers):
    from tz_moving_synth.collision import Collider

    _, _, seqs, meshes = tiny_split
    models = helpers.models_of(meshes)
    for seq in seqs:
        W = helpers.world_poses(seq)
        moving = np.isin(seq.truth().frames[0].object_ids, sorted(seq.moving_ids()))
        assert moving.any()
        speed = np.linalg.norm(np.diff(W[:, :, :3, 3], axis=0), axis=-1) * 10.0  # m/s at 10 fps
        assert np.all(speed[:, ~moving] < 1e-9)
        assert np.all(speed[:, moving] <= 0.3 * 1.5 + 0.2)  # planar speed <= 0.3 plus lift and tilt
        assert np.median(speed[:, moving]) >= 0.04
        mods = [models[n] for n in seq.object_names]
        col = Collider([m.mesh for m in mods])
        for t in range(len(W)):
            for i in range(len(mods)):
                z = (np.asarray(mods[i].mesh.vertices) @ W[t, i, :3, :3].T + W[t, i, :3, 3])[:, 2]
                assert z.min() >= -1e-6  # never below the table top
                for j in range(i + 1, len(mods)):
                    assert col.clearance(i, j, W[t, i], W[t, j]) > 0.0


def test_simulated_speeds_and_turn_rates():
    """A longer run of the motion model alone stays in its configured ranges."""
    import trimesh

    from tz_moving_synth.collision import Collider
    from tz_moving_synth.motion import MotionSettings, init_bodies, place, simulate

    meshes = [trimesh.creation.box((0.05, 0.04, 0.07)), trimesh.creation.cylinder(0.03, 0.08)]
    for m in meshes:
        m.apply_translation([0, 0, -m.bounds[0, 2]])
    rng = np.random.default_rng(3)
    s = MotionSettings(max_tilt=0.0, lift_prob=0.0)
    col = Collider(meshes)
    bodies = init_bodies(meshes, [True, True], rng, s)
    place(bodies, col, rng, 0.17)
    poses, gap = simulate(bodies, col, 60, rng, s)
    assert gap > 0
    v = np.linalg.norm(np.diff(poses[:, :, :2, 3], axis=0), axis=-1) * 10
    # a blocked object waits a sub-step (half a frame), so a few frames are slower than the range
    assert np.all(v <= 0.3 + 1e-6)
    in_range = v >= 0.05 - 1e-6
    assert in_range.mean() >= 0.85
    rel = np.einsum("tkji,tkjl->tkil", poses[:-1, :, :3, :3], poses[1:, :, :3, :3])
    w = np.degrees(np.linalg.norm(Rotation.from_matrix(rel.reshape(-1, 3, 3)).as_rotvec(), axis=1)) * 10
    w = w.reshape(v.shape)
    assert np.all(w <= 90 + 1e-6)
    assert (w[in_range] >= 20 - 1e-6).mean() >= 0.85
