"""Property tests of the grasp distance (docs/definitions.md): symmetric, flip-invariant, zero on itself."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from tracking_zoo.geometry import flip_grasp_rotation, grasp_distance, pairwise_grasp_distance

FAST = settings(max_examples=40, deadline=None)
ANGLE_TOL = 2e-6  # rad: arccos near 0 amplifies rounding of the trace (sqrt of eps)
coords = arrays(np.float64, (3,), elements=st.floats(-5.0, 5.0, allow_nan=False))


@st.composite
def rotations(draw) -> np.ndarray:
    """A random rotation (3, 3), sometimes exactly a flip of the identity or a quarter turn."""
    kind = draw(st.sampled_from(["random", "random", "random", "special"]))
    if kind == "special":
        return draw(st.sampled_from([np.eye(3), np.diag([1.0, -1.0, -1.0]), Rotation.from_euler("z", 90, degrees=True).as_matrix()]))
    return Rotation.random(random_state=draw(st.integers(0, 2**31 - 1))).as_matrix()


@FAST
@given(coords, rotations(), coords, rotations())
def test_distance_is_symmetric(t1, R1, t2, R2):
    dt12, dR12 = grasp_distance(t1, R1, t2, R2)
    dt21, dR21 = grasp_distance(t2, R2, t1, R1)
    assert dt12 == dt21
    assert abs(dR12 - dR21) <= ANGLE_TOL
    assert 0.0 <= dR12 <= np.pi


@FAST
@given(coords, rotations(), coords, rotations(), st.booleans(), st.booleans())
def test_distance_ignores_the_gripper_flip(t1, R1, t2, R2, flip1, flip2):
    base = grasp_distance(t1, R1, t2, R2)
    F1 = flip_grasp_rotation(R1) if flip1 else R1
    F2 = flip_grasp_rotation(R2) if flip2 else R2
    flipped = grasp_distance(t1, F1, t2, F2)
    assert base[0] == flipped[0]
    assert abs(base[1] - flipped[1]) <= ANGLE_TOL


@FAST
@given(coords, rotations())
def test_distance_to_itself_and_its_flip_is_zero(t, R):
    dt, dR = grasp_distance(t, R, t, R)
    assert dt == 0.0 and dR <= ANGLE_TOL
    _, dRf = grasp_distance(t, R, t, flip_grasp_rotation(R))
    assert dRf <= ANGLE_TOL


@FAST
@given(st.lists(st.tuples(coords, rotations()), min_size=1, max_size=5), st.lists(st.tuples(coords, rotations()), min_size=1, max_size=5))
def test_pairwise_agrees_with_pointwise(a, b):
    t1, R1 = np.array([x[0] for x in a]), np.array([x[1] for x in a])
    t2, R2 = np.array([x[0] for x in b]), np.array([x[1] for x in b])
    dt, dR = pairwise_grasp_distance(t1, R1, t2, R2)
    for i in range(len(a)):
        for j in range(len(b)):
            dti, dRi = grasp_distance(t1[i], R1[i], t2[j], R2[j])
            assert abs(dt[i, j] - dti) <= 1e-12 and abs(dR[i, j] - dRi) <= ANGLE_TOL
