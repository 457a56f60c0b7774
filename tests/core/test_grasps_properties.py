"""Property tests of GraspGroup: npy round trips, slicing, immutability."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from tracking_zoo.conventions import GRASP_ARRAY_LEN
from tracking_zoo.grasps import GraspGroup

FAST = settings(max_examples=30, deadline=None)
finite = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)


@st.composite
def grasp_groups(draw, max_size: int = 12) -> GraspGroup:
    """Random valid groups: random rotations, finite columns, random track ids."""
    n = draw(st.integers(0, max_size))
    seed = draw(st.integers(0, 2**31 - 1))
    R = Rotation.random(n, random_state=seed).as_matrix().reshape(n, 3, 3) if n else np.zeros((0, 3, 3))
    t = draw(arrays(np.float64, (n, 3), elements=finite))
    cols = draw(arrays(np.float64, (n, 5), elements=finite))
    ids = draw(arrays(np.int64, (n,), elements=st.integers(-1, 1000)))
    return GraspGroup.from_parts(R, t, scores=cols[:, 0], widths=cols[:, 1], heights=cols[:, 2], depths=cols[:, 3],
                                 object_ids=np.round(cols[:, 4]), track_ids=ids)


@FAST
@given(grasp_groups())
def test_npy_round_trip_is_bit_exact(tmp_path_factory, g):
    path = tmp_path_factory.mktemp("npy") / "g.npy"
    g.save_npy(path)
    back = GraspGroup.from_npy(path)
    assert back.array.shape == (len(g), GRASP_ARRAY_LEN)
    assert back.array.tobytes() == g.array.tobytes()
    # The file is graspnetAPI's: a bare (N, 17) float64 array, no track ids inside.
    raw = np.load(path)
    assert raw.dtype == np.float64 and raw.shape == (len(g), GRASP_ARRAY_LEN)
    assert np.all(back.track_ids == -1)


@FAST
@given(grasp_groups(), st.data())
def test_slicing_agrees_with_the_array(g, data):
    start = data.draw(st.integers(-len(g) - 2, len(g) + 2))
    stop = data.draw(st.integers(-len(g) - 2, len(g) + 2))
    step = data.draw(st.sampled_from([1, 2, 3, -1, -2]))
    sl = slice(start, stop, step)
    part = g[sl]
    assert np.array_equal(part.array, g.array[sl])
    assert np.array_equal(part.track_ids, g.track_ids[sl])
    mask = data.draw(arrays(np.bool_, (len(g),)))
    assert np.array_equal(g[mask].array, g.array[mask])
    assert np.array_equal(g[mask].track_ids, g.track_ids[mask])
    if len(g):
        i = data.draw(st.integers(-len(g), len(g) - 1))
        one = g[i]
        assert len(one) == 1 and np.array_equal(one.array[0], g.array[i]) and one.track_ids[0] == g.track_ids[i]
        idx = data.draw(arrays(np.int64, (data.draw(st.integers(0, 6)),), elements=st.integers(0, len(g) - 1)))
        assert np.array_equal(g[idx].array, g.array[idx])


@FAST
@given(grasp_groups(max_size=6))
def test_out_of_range_int_index_raises(g):
    with pytest.raises(IndexError):
        g[len(g)]
    with pytest.raises(IndexError):
        g[-len(g) - 1]


@FAST
@given(grasp_groups(), st.floats(0.0, 1.0))
def test_groups_are_immutable_and_methods_copy(g, score):
    before = g.array.copy(), g.track_ids.copy()
    with pytest.raises(ValueError):
        g.array[..., 0] = 1.0
    with pytest.raises(ValueError):
        g.track_ids[...] = 3
    with pytest.raises(AttributeError):
        g.array = np.zeros((0, GRASP_ARRAY_LEN))  # frozen dataclass
    for derived in (g.with_columns(scores=score), g.sort_by_score(), g.transform(np.eye(4)), g[::-1]):
        assert not derived.array.flags.writeable
        assert derived.array is not g.array
    assert np.array_equal(g.array, before[0]) and np.array_equal(g.track_ids, before[1])


@FAST
@given(arrays(np.float64, (3, GRASP_ARRAY_LEN), elements=finite))
def test_a_caller_array_is_copied_not_frozen(arr):
    arr[:, 4:13] = np.eye(3).ravel()
    g = GraspGroup(arr)
    first = float(arr[0, 0])
    arr[0, 0] = first + 1.0  # the caller's array stays writable and does not leak into the group
    assert g.array[0, 0] == first
    assert arr.flags.writeable
