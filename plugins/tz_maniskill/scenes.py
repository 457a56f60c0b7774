"""The scene list of an executor run: single-object scenes and multi-object scenes.

Multi-object scenes hold similar or identical objects, as in the paper's Table 4: the first half
holds three copies of one object, the second half three different objects of one family when the
object set has families with three members, else three consecutive objects of the set.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SceneSpec:
    """name: e.g. "single/cube" or "multi/identical_cube"; kind: "single" | "multi"; objects: model indices."""

    name: str
    kind: str
    objects: tuple[int, ...]


def scene_list(models: list, kind: str, num_single: int, num_multi: int, per_scene: int = 3) -> list[SceneSpec]:
    """The run's scenes for ``kind`` in "single", "multi", "all"."""
    out: list[SceneSpec] = []
    n = len(models)
    if kind in ("single", "all"):
        # One object per family first (the set's variety), then the rest in order.
        first: dict[str, int] = {}
        for i, m in enumerate(models):
            first.setdefault(str(getattr(m, "family", m.name)), i)
        order = list(first.values()) + [i for i in range(n) if i not in first.values()]
        for i in order[:num_single]:
            out.append(SceneSpec(f"single/{models[i].name}", "single", (i,)))
    if kind in ("multi", "all") and num_multi > 0:
        # Families in order of first appearance; identical scenes take families 0, 2, 4, ...,
        # similar scenes families 1, 3, 5, ... (three members of one family), so both kinds vary.
        families: dict[str, list[int]] = {}
        for i, m in enumerate(models):
            families.setdefault(str(getattr(m, "family", "")) or m.name, []).append(i)
        fams = list(families.values())
        triples = [v for v in fams if len(v) >= per_scene]
        multi: list[SceneSpec] = []
        n_identical = (num_multi + 1) // 2
        for j in range(n_identical):
            i = fams[(2 * j) % len(fams)][0]
            multi.append(SceneSpec(f"multi/identical_{models[i].name}", "multi", (i,) * per_scene))
        for j in range(num_multi - n_identical):
            if triples:
                idx = tuple(triples[(2 * j + 1) % len(triples)][:per_scene])
                label = f"similar_{getattr(models[idx[0]], 'family', '') or models[idx[0]].name}"
            else:  # no family with enough members: consecutive objects of the set
                s = (per_scene * j) % n
                idx = tuple((s + k) % n for k in range(per_scene))
                label = "mixed_" + "_".join(models[i].name for i in idx)
            multi.append(SceneSpec(f"multi/{label}", "multi", idx))
        out += multi
    return out


def tray_offsets(count: int, rng: np.random.Generator, radius: float = 0.085) -> np.ndarray:
    """(count, 3) object places (dx, dy, dyaw) on the tray: one at the centre, or evenly on a circle."""
    if count == 1:
        return np.array([[0.0, 0.0, rng.uniform(-np.pi, np.pi)]])
    a0 = rng.uniform(0, 2 * np.pi)
    ang = a0 + 2 * np.pi * np.arange(count) / count
    return np.stack([radius * np.cos(ang), radius * np.sin(ang), rng.uniform(-np.pi, np.pi, count)], axis=1)
