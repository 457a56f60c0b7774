"""Fixtures for the objects tests: a hand-sized box and reduced annotation settings."""

from __future__ import annotations

import pytest

from tracking_zoo.objects.annotation import AnnotationSettings
from tracking_zoo.objects.library import make_procedural

BOX = (0.04, 0.06, 0.03)  # extents (m) along x, y, z


@pytest.fixture(scope="session")
def box():
    """A 4 x 6 x 3 cm box resting on z = 0, centred in x/y."""
    return make_procedural("box", {"sx": BOX[0], "sy": BOX[1], "sz": BOX[2]}, "box_test", texture_seed=1)


@pytest.fixture(scope="session")
def small_settings():
    """Reduced lattice for fast tests: 30 points, 30 views, 12 angles, 4 depths."""
    return AnnotationSettings(num_points=30, num_views=30)
