"""Procedural shape families, built with trimesh.

Each :class:`Family` builds a watertight mesh in metres from a parameter dict and knows
its shape symmetry. It has two parameter boxes: ``seen`` (the ranges used for training and
the ``seen`` split) and ``similar`` (ranges outside ``seen``, for the ``similar`` split).
Builders place the mesh in its own frame: resting on z = 0, bounding box centred in x/y.
Every object keeps a closing width below 10 cm somewhere so a parallel-jaw gripper can hold it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..frames import Symmetry
from ..geometry import make_pose

Ranges = dict[str, tuple[float, float]]


@dataclass(frozen=True)
class Family:
    """A shape family: ``build(params) -> (mesh, symmetry kind)`` plus its two parameter boxes.

    ``symmetry`` is one of "none", "d2" (pi turns about x, y, z through the box centre),
    "c2x" / "c2y" (one pi turn about that axis), "rev_x" / "rev_z" (revolution).
    """

    name: str
    build: Callable[[dict[str, float]], object]
    symmetry: str
    seen: Ranges
    similar: Ranges

    def sample(self, rng: np.random.Generator, which: str) -> dict[str, float]:
        """Draw parameters uniformly from the ``which`` ("seen" / "similar") box."""
        box = self.seen if which == "seen" else self.similar
        params = {k: float(rng.uniform(lo, hi)) for k, (lo, hi) in box.items()}
        for k, (lo, hi) in self.seen.items():  # keys only given in `seen` are shared
            params.setdefault(k, float(rng.uniform(lo, hi)))
        return params


# -- helpers -----------------------------------------------------------------
def _trimesh():
    import trimesh

    return trimesh


def _rot(axis: str, angle: float) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler(axis, angle).as_matrix()


def _moved(mesh, R: np.ndarray | None = None, t=(0.0, 0.0, 0.0)):
    m = mesh.copy()
    m.apply_transform(make_pose(np.eye(3) if R is None else R, np.asarray(t, dtype=np.float64)))
    return m


def _union(meshes: list):
    trimesh = _trimesh()
    return trimesh.boolean.union(meshes, engine="manifold")


# -- primitive families -------------------------------------------------------
def _box(p):
    return _trimesh().creation.box(extents=(p["sx"], p["sy"], p["sz"]))


def _cylinder(p):
    return _trimesh().creation.cylinder(radius=p["r"], height=p["h"], sections=48)


def _capsule(p):
    # trimesh's capsule is along z; lay it along x.
    cap = _trimesh().creation.capsule(height=p["length"], radius=p["r"], count=[24, 24])
    return _moved(cap, _rot("y", np.pi / 2))


def _ellipsoid(p):
    m = _trimesh().creation.icosphere(subdivisions=4)
    m.vertices = m.vertices * np.array([p["a"], p["b"], p["c"]])
    return m


def _superquadric(p):
    # Signed-power map of a sphere: a star-shaped superellipsoid, watertight by construction.
    m = _trimesh().creation.icosphere(subdivisions=4)
    v = m.vertices
    e = np.array([p["e"], p["e"], p["e_z"]])
    m.vertices = np.sign(v) * np.abs(v) ** e * np.array([p["a"], p["b"], p["c"]])
    return m


def _revolve(profile: np.ndarray, sections: int = 64):
    """Solid of revolution about z of a (K, 2) (radius, z) profile that starts and ends on the axis."""
    return _trimesh().creation.revolve(profile, sections=sections)


# -- composite families ------------------------------------------------------
def _mug(p):
    trimesh = _trimesh()
    r, h, wall = p["r"], p["h"], 0.005
    outer = trimesh.creation.cylinder(radius=r, height=h, sections=64)
    inner = _moved(trimesh.creation.cylinder(radius=r - wall, height=h, sections=64), t=(0, 0, wall + 1e-4))
    cup = trimesh.boolean.difference([outer, inner], engine="manifold")
    R_major, r_minor = p["handle_R"], p["handle_r"]
    handle = trimesh.creation.torus(major_radius=R_major, minor_radius=r_minor, major_sections=48, minor_sections=16)
    handle = _moved(handle, _rot("x", np.pi / 2), t=(r + R_major - 2 * r_minor, 0, 0.05 * h))
    return _union([cup, handle])


def _bottle(p):
    rb, hb, rn, hn = p["r"], p["h"], p["neck_r"], p["neck_h"]
    shoulder = 0.4 * rb + 0.01
    s = np.linspace(0, np.pi / 2, 8)
    shoulder_pts = np.stack([rn + (rb - rn) * np.cos(s), hb + shoulder * np.sin(s)], 1)
    profile = np.concatenate(
        [
            [[0.0, 0.0], [rb - 0.004, 0.0], [rb, 0.004]],
            shoulder_pts,
            [[rn, hb + shoulder + hn], [0.0, hb + shoulder + hn]],
        ]
    )
    return _revolve(profile)


def _hammer(p):
    trimesh = _trimesh()
    L, rh = p["handle_len"], p["handle_r"]
    handle = _moved(trimesh.creation.cylinder(radius=rh, height=L, sections=32), _rot("y", np.pi / 2))
    head = trimesh.creation.box(extents=(p["head_w"], p["head_len"], p["head_h"]))
    head = _moved(head, t=(L / 2 - p["head_w"] / 2, 0, 0))
    return _union([handle, head])


def _lshape(p):
    trimesh = _trimesh()
    t, h = p["t"], p["h"]
    a = _moved(trimesh.creation.box(extents=(p["arm_a"], t, h)), t=(p["arm_a"] / 2, t / 2, 0))
    b_len = p["arm_a"] * p["ratio"]  # unequal arms: no pi-turn symmetry about the diagonal
    b = _moved(trimesh.creation.box(extents=(t, b_len, h)), t=(t / 2, b_len / 2, 0))
    return _union([a, b])


def _tshape(p):
    trimesh = _trimesh()
    t, h = p["t"], p["h"]
    bar = trimesh.creation.box(extents=(p["bar"], t, h))
    stem = _moved(trimesh.creation.box(extents=(t, p["stem"], h)), t=(0, -(p["stem"] / 2 + t / 2 - 1e-3), 0))
    return _union([bar, stem])


def _banana(p):
    """A tapered tube along a circular arc; the stem end is thinner than the tip, so no symmetry."""
    trimesh = _trimesh()
    R, span, r0 = p["arc_R"], p["arc_deg"] * np.pi / 180, p["r"]
    n_s, n_c = 40, 20
    s = np.linspace(0.0, 1.0, n_s)
    theta = (s - 0.5) * span
    centre = np.stack([R * np.sin(theta), R * (1 - np.cos(theta)), np.zeros_like(s)], 1)
    tangent = np.stack([np.cos(theta), np.sin(theta), np.zeros_like(s)], 1)
    normal = np.stack([-np.sin(theta), np.cos(theta), np.zeros_like(s)], 1)
    binormal = np.cross(tangent, normal)
    # Radius profile: 0 at both ends, asymmetric bulge.
    radius = r0 * np.sin(np.pi * s) ** 0.6 * (0.55 + 0.45 * s)
    phi = np.linspace(0, 2 * np.pi, n_c, endpoint=False)
    rings = centre[1:-1, None, :] + radius[1:-1, None, None] * (
        np.cos(phi)[None, :, None] * normal[1:-1, None, :] + np.sin(phi)[None, :, None] * binormal[1:-1, None, :]
    )
    verts = np.concatenate([centre[:1], rings.reshape(-1, 3), centre[-1:]])
    faces = []
    n_r = n_s - 2
    idx = lambda i, j: 1 + i * n_c + (j % n_c)  # noqa: E731
    for j in range(n_c):
        faces.append([0, idx(0, j + 1), idx(0, j)])
        faces.append([len(verts) - 1, idx(n_r - 1, j), idx(n_r - 1, j + 1)])
        for i in range(n_r - 1):
            faces.append([idx(i, j), idx(i, j + 1), idx(i + 1, j + 1)])
            faces.append([idx(i, j), idx(i + 1, j + 1), idx(i + 1, j)])
    mesh = trimesh.Trimesh(verts, np.asarray(faces), process=True)
    if mesh.volume < 0:
        mesh.invert()
    return mesh


def _dumbbell(p):
    trimesh = _trimesh()
    L, rs, rb = p["bar_len"], p["ball_r"], p["bar_r"]
    bar = _moved(trimesh.creation.cylinder(radius=rb, height=L, sections=32), _rot("y", np.pi / 2))
    balls = [_moved(trimesh.creation.icosphere(subdivisions=3, radius=rs), t=(sgn * L / 2, 0, 0)) for sgn in (-1, 1)]
    return _union([bar, *balls])


def _ring(p):
    return _trimesh().creation.torus(major_radius=p["R"], minor_radius=p["r"], major_sections=64, minor_sections=20)


FAMILIES: dict[str, Family] = {
    f.name: f
    for f in [
        Family("box", _box, "d2",
               seen={"sx": (0.03, 0.06), "sy": (0.04, 0.08), "sz": (0.03, 0.08)},
               similar={"sx": (0.015, 0.028), "sy": (0.09, 0.13), "sz": (0.015, 0.028)}),
        Family("cylinder", _cylinder, "rev_z",
               seen={"r": (0.02, 0.035), "h": (0.05, 0.12)},
               similar={"r": (0.01, 0.018), "h": (0.13, 0.17)}),
        Family("capsule", _capsule, "rev_x",
               seen={"r": (0.015, 0.025), "length": (0.04, 0.08)},
               similar={"r": (0.008, 0.013), "length": (0.09, 0.12)}),
        Family("ellipsoid", _ellipsoid, "d2",
               seen={"a": (0.025, 0.04), "b": (0.02, 0.03), "c": (0.015, 0.025)},
               similar={"a": (0.045, 0.06), "b": (0.012, 0.018), "c": (0.008, 0.013)}),
        Family("superquadric", _superquadric, "d2",
               seen={"a": (0.02, 0.035), "b": (0.02, 0.035), "c": (0.015, 0.03), "e": (0.5, 0.8), "e_z": (0.5, 0.8)},
               similar={"e": (0.2, 0.4), "e_z": (1.1, 1.4)}),
        Family("mug", _mug, "none",
               seen={"r": (0.03, 0.04), "h": (0.07, 0.1), "handle_R": (0.02, 0.028), "handle_r": (0.005, 0.007)},
               similar={"r": (0.022, 0.027), "h": (0.11, 0.13)}),
        Family("bottle", _bottle, "rev_z",
               seen={"r": (0.025, 0.035), "h": (0.08, 0.12), "neck_r": (0.01, 0.014), "neck_h": (0.02, 0.04)},
               similar={"r": (0.017, 0.022), "h": (0.13, 0.16), "neck_r": (0.006, 0.009)}),
        Family("hammer", _hammer, "c2x",
               seen={"handle_len": (0.14, 0.2), "handle_r": (0.01, 0.014), "head_len": (0.07, 0.1),
                     "head_w": (0.02, 0.03), "head_h": (0.03, 0.04)},
               similar={"handle_len": (0.21, 0.25), "head_len": (0.11, 0.13), "head_w": (0.035, 0.045)}),
        # Families never used in training (the `novel` split).
        Family("lshape", _lshape, "none",
               seen={"arm_a": (0.08, 0.12), "ratio": (0.5, 0.75), "t": (0.02, 0.03), "h": (0.02, 0.04)}, similar={}),
        Family("tshape", _tshape, "c2y",
               seen={"bar": (0.08, 0.12), "stem": (0.05, 0.09), "t": (0.02, 0.03), "h": (0.02, 0.04)}, similar={}),
        Family("banana", _banana, "none",
               seen={"arc_R": (0.08, 0.12), "arc_deg": (70.0, 100.0), "r": (0.016, 0.022)}, similar={}),
        Family("dumbbell", _dumbbell, "rev_x",
               seen={"bar_len": (0.06, 0.1), "ball_r": (0.018, 0.028), "bar_r": (0.008, 0.012)}, similar={}),
        Family("ring", _ring, "rev_z",
               seen={"R": (0.03, 0.045), "r": (0.008, 0.012)}, similar={}),
    ]
}

TRAIN_FAMILIES = ("box", "cylinder", "capsule", "ellipsoid", "superquadric", "mug", "bottle", "hammer")
NOVEL_FAMILIES = ("lshape", "tshape", "banana", "dumbbell", "ring")


def place_in_object_frame(mesh):
    """Move a mesh so it rests on z = 0 with its bounding box centred in x/y (in place); returns it."""
    lo, hi = mesh.bounds
    mesh.apply_translation([-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]])
    return mesh


def symmetry_for(kind: str, mesh) -> Symmetry:
    """The :class:`Symmetry` of a placed mesh for a family's symmetry kind (axes through the box centre)."""
    lo, hi = mesh.bounds
    c = (lo + hi) / 2
    if kind == "none":
        return Symmetry("none")
    if kind.startswith("rev_"):
        axis = {"x": [1.0, 0, 0], "y": [0, 1.0, 0], "z": [0, 0, 1.0]}[kind[-1]]
        return Symmetry("revolution", axis=np.array(axis), origin=c)
    turns = {"d2": ["x", "y", "z"], "c2x": ["x"], "c2y": ["y"]}[kind]
    Ts = [np.eye(4)]
    for ax in turns:
        R = _rot(ax, np.pi)
        Ts.append(make_pose(R, c - R @ c))
    return Symmetry("discrete", transforms=np.stack(Ts))
