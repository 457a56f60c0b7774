"""The oracle's tests run on the moving_synth tests' tiny split (2 sequences x 4 frames, 3000 points)."""

from plugins.moving_synth.conftest import tiny_split  # noqa: F401  (the fixture, shared)
