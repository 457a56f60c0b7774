"""Training windows and the paper's augmentation: points, object poses and camera poses move together."""

from __future__ import annotations

import numpy as np

from tracking_zoo.geometry import make_pose
from tracking_zoo.interfaces import TrainingSequence, TrainingTruth
from tz_gnn.stream_augment import WindowSettings, make_window

BOXES = (np.array([0.05, 0.04, 0.07]), np.array([0.12, 0.03, 0.04]))


def _box_sequence(T: int = 3, per_object: int = 400) -> TrainingSequence:
    """T frames of two boxes (on-surface points, object ids 1 and 2) sliding and turning, and 100 table points."""
    import trimesh
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(0)
    local = [trimesh.creation.box(e).sample(per_object, seed=k) for k, e in enumerate(BOXES)]
    poses = np.stack([[make_pose(Rotation.from_euler("z", 20 * i + 40 * k, degrees=True).as_matrix(),
                                 np.array([0.1 * k - 0.05 + 0.01 * i, 0.02 * i, 0.6])) for k in range(2)] for i in range(T)])
    pts, ids = [], []
    for i in range(T):
        obj = [p @ poses[i, k, :3, :3].T + poses[i, k, :3, 3] for k, p in enumerate(local)]
        table = np.c_[rng.uniform(-0.2, 0.2, (100, 2)), np.full(100, 0.7)]
        pts.append(np.concatenate(obj + [table]))
        ids.append(np.repeat(np.array([1, 2, 0], np.uint8), [per_object, per_object, 100]))
    truth = TrainingTruth(np.array([1, 2]), ["small", "long"], poses, np.stack(ids))
    N = len(pts[0])
    return TrainingSequence(0, np.stack(pts), rng.integers(0, 256, (T, N, 3)).astype(np.uint8), np.arange(T) / 10.0,
                            np.tile(np.eye(4), (T, 1, 1)), np.eye(3), (64, 48), truth)


def _surface_distance(points_local: np.ndarray, extents: np.ndarray) -> np.ndarray:
    """Distance (n,) of points (n, 3) in a centred box's frame to its surface."""
    q = np.abs(points_local) - extents / 2
    return np.abs(np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0))


def _world(points: np.ndarray, camera_pose: np.ndarray) -> np.ndarray:
    return points @ camera_pose[:3, :3].T + camera_pose[:3, 3]


def test_an_unaugmented_window_is_the_sequence_frames_padded():
    seq = _box_sequence()
    w = make_window(seq, 1, WindowSettings(window=2, frames=3, augment=False, max_objects=4), np.random.default_rng(0))
    assert w["frame_index"].tolist() == [1, 2]
    assert np.array_equal(w["points"], seq.points[1:].astype(np.float32))
    assert np.array_equal(w["object_ids"], [1, 2, 0, 0]) and w["object_poses"].shape == (2, 4, 4, 4)
    assert np.array_equal(w["object_poses"][:, :2], seq.truth.object_poses[1:])
    assert np.allclose(w["object_poses"][:, 2:], np.eye(4))
    assert np.allclose(w["colors"], seq.colors[1:] / 255.0) and w["colors"].dtype == np.float32


def test_augmented_points_stay_on_their_objects_at_the_augmented_poses():
    """Objects move (frame 0 untouched, the last frame by the whole draw), the scene rotation turns the
    camera with the points, so the table stays put in the world and every object point stays on its box."""
    seq = _box_sequence()
    w = make_window(seq, 0, WindowSettings(window=3, frames=3, augment=True), np.random.default_rng(5))
    assert np.allclose(_world(w["points"][0], w["camera_poses"][0]), _world(seq.points[0], seq.camera_poses[0]), atol=1e-5)
    moved = []
    for i in range(3):
        table = w["point_object_ids"][i] == 0
        assert np.allclose(_world(w["points"][i][table], w["camera_poses"][i]),
                           _world(seq.points[i][table], seq.camera_poses[i]), atol=1e-5)
        for k, extents in enumerate(BOXES):
            sel = w["point_object_ids"][i] == k + 1
            T = w["object_poses"][i, k]
            local = (w["points"][i, sel].astype(np.float64) - T[:3, 3]) @ T[:3, :3]
            assert _surface_distance(local, extents).max() < 1e-5
            world_move = _world(T[:3, 3], w["camera_poses"][i]) - _world(seq.truth.object_poses[i, k, :3, 3], seq.camera_poses[i])
            moved.append(np.linalg.norm(world_move))
    assert max(moved[:2]) < 1e-6 and max(moved[4:]) > 0.01
