"""Simulation assets: coacd convex parts and colour-split visuals, cached under TRACKING_ZOO_DATA."""

import json
from pathlib import Path

import numpy as np
import trimesh

from tz_maniskill import assets


def test_prepare_decomposes_once_and_splits_the_texture(data_root):
    l_block = [m for m in assets.primitive_models() if m.name == "l_block"][0]  # concave: > 1 convex part
    obj = assets.prepare(l_block)
    assert len(obj.collisions) >= 2
    for part in obj.collisions:
        assert trimesh.load(part).is_convex
    assert str(data_root) in obj.visual
    # The visual parts cover every face once, each with a colour from the texture's range.
    faces = sum(len(trimesh.load(p).faces) for p in obj.visual_parts)
    assert faces == len(l_block.mesh.faces)
    cols = np.array(obj.part_colors)
    assert cols.shape[1] == 3 and np.all((cols >= 0) & (cols <= 1)) and len(cols) > 1
    assert obj.height == np.ptp(l_block.mesh.vertices[:, 2])
    manifest = Path(obj.collisions[0]).parent / "MANIFEST.json"
    stamp = manifest.stat().st_mtime_ns
    again = assets.prepare(l_block)
    assert again == obj and manifest.stat().st_mtime_ns == stamp  # cached: nothing rewritten
    assert json.loads(manifest.read_text())["format_version"] == assets.FORMAT_VERSION
