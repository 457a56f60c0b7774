"""Dense labels: lattice, determinism, box widths, consistency with the evaluator, cache."""

from __future__ import annotations

import numpy as np
import pytest

from tracking_zoo.conventions import FRICTION_COEFFS
from tracking_zoo.objects.annotation import (
    AnnotationSettings,
    annotate,
    cache_path,
    compute_annotation,
    fibonacci_views,
    view_angle_rotations,
)
from tracking_zoo.objects.contacts import WIDTH_MARGIN
from tracking_zoo.objects.grasp_quality import grasp_quality

from .conftest import BOX


@pytest.fixture(scope="module")
def box_ann(box, small_settings):
    return compute_annotation(box, small_settings)


def test_view_lattice_and_rotations():
    v = fibonacci_views(300)
    assert np.allclose(np.linalg.norm(v, axis=1), 1)
    assert abs(v[:, 2].mean()) < 1e-9  # the lattice is balanced in z
    angles = np.arange(12) * np.pi / 12
    R = view_angle_rotations(-v, angles)
    assert R.shape == (300, 12, 3, 3)
    assert np.allclose(np.einsum("vaji,vajk->vaik", R, R), np.eye(3), atol=1e-9)
    assert np.allclose(np.linalg.det(R), 1)
    assert np.allclose(R[:, :, :, 0], -v[:, None, :])  # approach = -view for every angle
    # angle 0: closing axis horizontal, (-a_y, a_x, 0) normalised
    a = -v[5]
    y = np.array([-a[1], a[0], 0]) / np.hypot(a[0], a[1])
    assert np.allclose(R[5, 0, :, 1], y)


def test_shapes_and_value_sets(box_ann, small_settings):
    P, V, A, D = small_settings.num_points, small_settings.num_views, small_settings.num_angles, len(small_settings.depths)
    for arr in (box_ann.widths, box_ann.scores, box_ann.collision):
        assert arr.shape == (P, V, A, D)
    allowed = np.array(list(FRICTION_COEFFS) + [-1.0], dtype=np.float32)
    assert np.isin(np.unique(box_ann.scores), allowed).all()
    assert not box_ann.collision[box_ann.scores < 0].any()  # only evaluated where it scores
    assert np.all(box_ann.widths[box_ann.scores > 0] <= 0.1 + 1e-6)
    assert (box_ann.scores > 0).any() and (~box_ann.collision[box_ann.scores > 0]).any()


def test_determinism(box, small_settings, box_ann):
    again = compute_annotation(box, small_settings)
    for name in ("points", "views", "angles", "depths", "widths", "scores", "collision"):
        assert np.array_equal(getattr(again, name), getattr(box_ann, name)), name


def test_box_widths_match_its_extents(box_ann):
    """A label closing across a pair of box faces opens to the smallest width centred on its line
    that holds both faces, plus the clearance: (extent + 2 |offset|) / |cos(tilt)|."""
    R = box_ann.rotations()  # (V, A, 3, 3)
    p, v, a, d = np.nonzero(box_ann.scores > 0)
    x, y = R[v, a][:, :, 0], R[v, a][:, :, 1]
    c = box_ann.points[p] + (box_ann.depths[d] / 2)[:, None] * x  # the contact line's centre
    lo, hi = np.array([-BOX[0] / 2, -BOX[1] / 2, 0.0]), np.array([BOX[0] / 2, BOX[1] / 2, BOX[2]])
    mid = (lo + hi) / 2
    checked = 0
    for axis in (0, 1, 2):
        cos = np.abs(y[:, axis])
        off = np.abs(c[:, axis] - mid[axis])
        expected = (BOX[axis] + 2 * off) / np.maximum(cos, 1e-9)
        # keep the lines that cross exactly these two faces (both exits inside the other extents)
        e1 = c + (BOX[axis] / 2 + off)[:, None] / np.maximum(cos, 1e-9)[:, None] * y * np.sign(y[:, axis])[:, None]
        e2 = c - (BOX[axis] / 2 + off)[:, None] / np.maximum(cos, 1e-9)[:, None] * y * np.sign(y[:, axis])[:, None]
        others = [k for k in range(3) if k != axis]
        inside = np.ones(len(p), bool)
        for e in (e1, e2):
            inside &= np.all((e[:, others] > lo[others] + 1e-3) & (e[:, others] < hi[others] - 1e-3), axis=1)
        sel = inside & (cos > 0.9) & (off < 1e-3)  # centred lines: exact, no dependence on the far contact
        if sel.any():
            checked += int(sel.sum())
            got = box_ann.widths[p[sel], v[sel], a[sel], d[sel]] - WIDTH_MARGIN
            assert np.allclose(got, expected[sel], atol=1e-4), axis
    assert checked > 0


def test_labels_pass_the_evaluator(box, box_ann):
    """Every collision-free label, judged on its own pose by grasp_quality, gets its label back."""
    g = box_ann.grasps()
    sel = g[np.random.default_rng(0).choice(len(g), size=min(400, len(g)), replace=False)]
    T = np.eye(4)
    T[:3, 3] = [0.02, -0.01, 0.5]
    q = grasp_quality(sel.transform(T), {1: box.info()}, {1: T}, None)
    assert np.allclose(q.scores, 1.1 - sel.scores, atol=1e-6)
    mu04 = box_ann.grasps(max_mu=0.4)
    assert len(mu04) <= len(g) and np.all(1.1 - mu04.scores <= 0.4 + 1e-6)


def test_cache_roundtrip_and_corrupt_file(box, data_root):
    settings = AnnotationSettings(num_points=12, num_views=12, num_angles=6)
    first = annotate(box, settings)
    path = cache_path(box, settings)
    assert path.is_file() and str(path).startswith(str(data_root))
    again = annotate(box, settings)
    for name in ("points", "widths", "scores", "collision"):
        assert np.array_equal(getattr(first, name), getattr(again, name)), name
    path.write_bytes(b"not an npz")
    third = annotate(box, settings)  # recomputed, not an error
    assert np.array_equal(third.scores, first.scores)
    other = AnnotationSettings(num_points=12, num_views=12, num_angles=4)
    assert cache_path(box, other) != path
