"""Surface textures that reveal an object's orientation.

A texture is a colour per mesh vertex, a function of the vertex position in the object
frame, so it moves with the object. A uniform colour (or one that is constant around a
symmetry axis) would hide rotations about that axis from an appearance-based tracker, so
every texture has a base colour, a few saturated patches at random surface points and a
set of stripes across a random direction.
"""

from __future__ import annotations

import colorsys

import numpy as np


def orientation_texture(vertices: np.ndarray, rng: np.random.Generator, num_patches: int = 3) -> np.ndarray:
    """Colours (V, 3) float32 in [0, 1] for vertices (V, 3) in metres, drawn from ``rng``."""
    v = np.asarray(vertices, dtype=np.float64)
    lo, hi = v.min(0), v.max(0)
    size = float(np.linalg.norm(hi - lo))
    hue0 = rng.uniform()
    base = np.array(colorsys.hsv_to_rgb(hue0, rng.uniform(0.15, 0.35), rng.uniform(0.55, 0.8)))
    colors = np.tile(base, (len(v), 1))

    # Stripes: dark bands across a random direction (period 1.5-3 cm).
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    period = rng.uniform(0.015, 0.03)
    phase = rng.uniform(0, 2 * np.pi)
    band = np.sin(2 * np.pi * (v @ direction) / period + phase) > 0.6
    colors[band] *= 0.45

    # Patches: spherical caps of distinct saturated hues around random vertices.
    centres = v[rng.choice(len(v), size=num_patches, replace=False)]
    for k, c in enumerate(centres):
        hue = (hue0 + (k + 1) / (num_patches + 1)) % 1.0
        rgb = np.array(colorsys.hsv_to_rgb(hue, 0.9, 0.95))
        radius = rng.uniform(0.15, 0.3) * size
        inside = np.linalg.norm(v - c, axis=1) < radius
        colors[inside] = rgb
    return np.clip(colors, 0.0, 1.0).astype(np.float32)
