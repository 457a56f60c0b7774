import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tracking_zoo import GraspGroup
from tracking_zoo.errors import DataError, InputError


def random_group(n=8, seed=0):
    rng = np.random.default_rng(seed)
    R = Rotation.random(n, random_state=seed).as_matrix()
    t = rng.uniform(-0.5, 0.5, (n, 3))
    return GraspGroup.from_parts(R, t, scores=rng.uniform(0, 1, n), widths=0.05, object_ids=3)


def test_layout_matches_graspnet_columns():
    g = random_group(3)
    assert g.array.shape == (3, 17) and g.array.dtype == np.float64
    np.testing.assert_allclose(g.array[:, 4:13].reshape(-1, 3, 3), g.rotation_matrices)
    np.testing.assert_allclose(g.array[:, 13:16], g.translations)
    assert list(g.object_ids) == [3, 3, 3]
    assert list(g.track_ids) == [-1, -1, -1]


def test_save_npy_is_byte_compatible_with_np_save(tmp_path):
    g = random_group()
    g.save_npy(tmp_path / "ours.npy")
    np.save(tmp_path / "theirs.npy", g.array)  # what graspnetAPI's save_npy does
    assert (tmp_path / "ours.npy").read_bytes() == (tmp_path / "theirs.npy").read_bytes()
    back = GraspGroup.from_npy(tmp_path / "ours.npy")
    np.testing.assert_array_equal(back.array, g.array)


def test_indexing_int_slice_mask():
    g = random_group(6).with_columns(track_ids=np.arange(6))
    assert len(g[2]) == 1 and g[2].track_ids[0] == 2
    assert len(g[-1]) == 1 and g[-1].track_ids[0] == 5
    assert list(g[1:4].track_ids) == [1, 2, 3]
    mask = g.track_ids % 2 == 0
    assert list(g[mask].track_ids) == [0, 2, 4]
    assert list(g[np.array([5, 0])].track_ids) == [5, 0]
    with pytest.raises(IndexError):
        g[6]


def test_concat_stacks_a_list_and_refuses_a_group():
    a, b = random_group(3, seed=1), random_group(2, seed=2).with_columns(track_ids=[7, 8])
    c = GraspGroup.concat([a, b])
    np.testing.assert_array_equal(c.array, np.concatenate([a.array, b.array]))
    assert list(c.track_ids) == [-1, -1, -1, 7, 8]
    assert len(GraspGroup.concat([])) == 0
    with pytest.raises(TypeError, match=r"list of groups"):
        a.concat(b)  # would have stacked b's rows alone


def test_immutable_and_transform_returns_new_group():
    g = random_group(4)
    with pytest.raises(ValueError):
        g.array[0, 0] = 5.0
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("z", 90, degrees=True).as_matrix()
    T[:3, 3] = [1.0, 2.0, 3.0]
    moved = g.transform(T)
    assert moved is not g
    np.testing.assert_allclose(moved.poses, T @ g.poses, atol=1e-12)
    np.testing.assert_allclose(g.transform(T).transform(np.linalg.inv(T)).array, g.array, atol=1e-12)


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.zeros((3, 16)), "shape"),
        (np.full((1, 17), np.nan), "NaN"),
    ],
)
def test_bad_arrays_are_rejected(bad, message):
    with pytest.raises(InputError, match=message):
        GraspGroup(bad)


def test_non_orthonormal_rotation_is_rejected():
    arr = random_group(2).array.copy()
    arr[0, 4:13] = np.arange(9)
    with pytest.raises(InputError, match="orthonormal"):
        GraspGroup(arr)


def test_nan_in_transform_is_rejected():
    T = np.eye(4)
    T[0, 3] = np.nan
    with pytest.raises(InputError, match="NaN"):
        random_group(2).transform(T)


def test_corrupt_npy_is_a_data_error(tmp_path):
    path = tmp_path / "g.npy"
    random_group().save_npy(path)
    path.write_bytes(path.read_bytes()[:50])
    with pytest.raises(DataError, match="g.npy"):
        GraspGroup.from_npy(path)


def test_sort_and_nms():
    R = np.repeat(np.eye(3)[None], 3, axis=0)
    t = np.array([[0, 0, 0], [0.01, 0, 0], [0.2, 0, 0]], dtype=float)
    g = GraspGroup.from_parts(R, t, scores=[0.5, 0.9, 0.1])
    assert list(g.sort_by_score().scores) == [0.9, 0.5, 0.1]
    kept = g.nms()
    assert list(kept.scores) == [0.9, 0.1]


def test_repairing_rotations_projects_round_off_only():
    from tracking_zoo.grasps import nearest_rotations, orthonormality_error, repairing_rotations

    arr = random_group(3).array.copy()
    R = arr[:, 4:13].reshape(-1, 3, 3).copy()
    arr[0, 4:13] = (R[0] * (1 + np.array([1.5e-4, 0.0, -1e-4]))).reshape(9)  # ~3e-4 off, as float32 networks give
    with pytest.raises(InputError, match="orthonormal"):
        GraspGroup(arr)
    with repairing_rotations():
        g = GraspGroup(arr)
    assert orthonormality_error(g.rotation_matrices).max() < 1e-12
    np.testing.assert_allclose(g.rotation_matrices[0], R[0], atol=5e-4)
    np.testing.assert_array_equal(g.array[1:], arr[1:])  # rows already orthonormal are kept bit for bit
    np.testing.assert_allclose(nearest_rotations(R), R, atol=1e-12)
    arr[0, 4:13] = np.arange(9)
    with repairing_rotations(), pytest.raises(InputError, match="orthonormal"):
        GraspGroup(arr)  # garbage is not round-off
