"""The physical grasp tests shared by the labels, the evaluation and the analytic detector.

* :func:`closing_contacts` -- where the two fingers touch a mesh when they close: one ray per
  finger cast with open3d's ``RaycastingScene`` along the closing axis, from the open finger
  position inward.
* :func:`min_friction` / :func:`friction_score` -- the two-contact antipodal test: a grasp holds
  with friction coefficient mu when the angle between each contact's inward normal and the line
  joining the contacts is at most arctan(mu) (dex-net's force closure with two contacts).
* :func:`gripper_points_mask` -- which points lie inside the gripper body (fingers, base and the
  approach column behind it), the official collision detector's boxes.

Where the contacts are taken: a GraspNet grasp centre lies on the object surface and the fingers
reach ``depth`` beyond it, so the closing line through the centre itself would only graze the
surface. The contacts are taken on the closing line half-way into the grasped material, at
``t + depth / 2 * approach``; the labels and the evaluation both use this one rule.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..conventions import FINGER_LENGTH, FINGER_WIDTH, FRICTION_COEFFS, GRIPPER_HEIGHT, MAX_GRASP_WIDTH

#: Length of the approach column behind the gripper base that must be free too (m), as
#: graspnet-baseline's ``ModelFreeCollisionDetector.detect(approach_dist=0.05)``.
APPROACH_DIST = 0.05
#: Clearance added to the contact width for a label's opening width (m, both sides together).
WIDTH_MARGIN = 0.01
#: Rays per chunk when casting (bounds memory: ~100 bytes per ray).
RAY_CHUNK = 1 << 20


def raycasting_scene(meshes: list) -> object:
    """An open3d ``RaycastingScene`` of trimesh meshes; geometry id i = meshes[i]."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    for mesh in meshes:
        tm = o3d.t.geometry.TriangleMesh(
            o3d.core.Tensor(np.asarray(mesh.vertices, dtype=np.float32)),
            o3d.core.Tensor(np.asarray(mesh.faces, dtype=np.int32)),
        )
        scene.add_triangles(tm)
    return scene


def cast(scene, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cast rays (N, 3) + (N, 3) unit: (t_hit (N,) float32, inf = miss; normals (N, 3); geometry ids (N,))."""
    import open3d as o3d

    n = len(origins)
    t_hit = np.empty(n, np.float32)
    normals = np.empty((n, 3), np.float32)
    gids = np.empty(n, np.int64)
    for s in range(0, n, RAY_CHUNK):
        e = min(n, s + RAY_CHUNK)
        rays = np.concatenate([origins[s:e], directions[s:e]], axis=1).astype(np.float32)
        out = scene.cast_rays(o3d.core.Tensor(rays))
        t_hit[s:e] = out["t_hit"].numpy()
        normals[s:e] = out["primitive_normals"].numpy()
        gids[s:e] = out["geometry_ids"].numpy().astype(np.int64)
    return t_hit, normals, gids


@dataclass(frozen=True)
class Contacts:
    """Result of closing M grasps on a scene of meshes.

    valid (M,) bool: both fingers touch the same mesh from outside, in order;
    width (M,) float32 m: distance between the contacts (0 where invalid);
    span (M,) float32 m: the smallest opening centred on the line's midpoint that holds both contacts,
    2 max(|offset_1|, |offset_2|) (0 where invalid);
    mu (M,) float32: smallest friction coefficient that holds (inf where invalid);
    points (M, 2, 3) float32 m; normals (M, 2, 3) outward unit; geometry (M,) int64 (-1 where invalid);
    inside (M,) bool: a finger started inside a mesh (the object is wider than the opening there).
    """

    valid: np.ndarray
    width: np.ndarray
    span: np.ndarray
    mu: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    geometry: np.ndarray
    inside: np.ndarray


def closing_contacts(scene, centres: np.ndarray, closing: np.ndarray, open_widths: np.ndarray | float) -> Contacts:
    """Close M parallel jaws on ``scene``.

    centres (M, 3): the closing line's midpoint; closing (M, 3) unit: the closing axis (grasp y);
    open_widths (M,) or scalar m: where the fingers start, at centre -+ width/2 * closing.
    Finger 1 moves along +closing from centre - w/2 * closing, finger 2 along -closing; each
    stops at the first surface it meets. A finger whose first hit leaves a mesh started inside it.
    """
    c = np.asarray(centres, dtype=np.float32).reshape(-1, 3)
    y = np.asarray(closing, dtype=np.float32).reshape(-1, 3)
    m = len(c)
    w = np.broadcast_to(np.asarray(open_widths, dtype=np.float32), (m,))
    half = (w / 2)[:, None] * y
    origins = np.concatenate([c - half, c + half])
    dirs = np.concatenate([y, -y])
    t, n, g = cast(scene, origins, dirs)
    t1, t2 = t[:m], t[m:]
    n1, n2 = n[:m], n[m:]
    g1, g2 = g[:m], g[m:]
    d1 = np.einsum("ij,ij->i", n1, y)  # outward normal vs finger 1's motion (+y): < 0 when entering
    d2 = np.einsum("ij,ij->i", n2, y)  # finger 2 moves along -y: entering when n2 . y > 0
    hit = np.isfinite(t1) & np.isfinite(t2) & (t1 <= w) & (t2 <= w)
    inside = (np.isfinite(t1) & (d1 > 0)) | (np.isfinite(t2) & (d2 < 0))
    width = w - np.where(np.isfinite(t1), t1, 0) - np.where(np.isfinite(t2), t2, 0)
    valid = hit & ~inside & (d1 < 0) & (d2 > 0) & (width > 0) & (g1 == g2)
    # Antipodal angles: inward normal -n1 against the line +y towards contact 2, -n2 against -y.
    cos1 = np.clip(-d1, 1e-6, 1.0)
    cos2 = np.clip(d2, 1e-6, 1.0)
    tan = np.sqrt(1.0 - np.minimum(cos1, cos2) ** 2) / np.minimum(cos1, cos2)
    mu = np.where(valid, tan, np.inf).astype(np.float32)
    p1 = c - half + np.where(np.isfinite(t1), t1, 0)[:, None] * y
    p2 = c + half - np.where(np.isfinite(t2), t2, 0)[:, None] * y
    off1 = -w / 2 + np.where(np.isfinite(t1), t1, 0)
    off2 = w / 2 - np.where(np.isfinite(t2), t2, 0)
    span = 2 * np.maximum(np.abs(off1), np.abs(off2))
    return Contacts(
        valid=valid,
        width=np.where(valid, width, 0).astype(np.float32),
        span=np.where(valid, span, 0).astype(np.float32),
        mu=mu,
        points=np.stack([p1, p2], 1).astype(np.float32),
        normals=np.stack([n1, n2], 1),
        geometry=np.where(valid, g1, -1),
        inside=inside,
    )


def friction_score(mu_min: np.ndarray) -> np.ndarray:
    """(M,) smallest coefficient of ``FRICTION_COEFFS`` >= mu_min, -1 where none (or mu_min = inf)."""
    coeffs = np.asarray(FRICTION_COEFFS, dtype=np.float32)
    mu_min = np.asarray(mu_min, dtype=np.float32)
    idx = np.searchsorted(coeffs, mu_min - 1e-6, side="left")
    return np.where(idx < len(coeffs), coeffs[np.minimum(idx, len(coeffs) - 1)], -1.0).astype(np.float32)


def contact_line_centres(translations: np.ndarray, approach: np.ndarray, depths: np.ndarray) -> np.ndarray:
    """(M, 3) closing-line midpoints: t + depth / 2 * approach (see the module docstring)."""
    return np.asarray(translations) + (np.asarray(depths)[..., None] / 2) * np.asarray(approach)


def gripper_points_mask(
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    widths: np.ndarray | float,
    depths: np.ndarray | float,
    heights: np.ndarray | float = GRIPPER_HEIGHT,
    approach_dist: float = APPROACH_DIST,
) -> np.ndarray:
    """Which points, given in grasp-frame coordinates (broadcastable arrays), are inside the gripper.

    The gripper (see :mod:`tracking_zoo.gripper`): two fingers d - L < x < d, w/2 < |y| < w/2 + F;
    the base d - L - F < x <= d - L across |y| < w/2 + F; and, as graspnet-baseline's collision
    detector, an approach column of length ``approach_dist`` behind the base; all |z| < h/2.
    """
    half_w = np.asarray(widths) / 2
    ay = np.abs(y)
    back = np.asarray(depths) - FINGER_LENGTH
    body = (np.abs(z) < np.asarray(heights) / 2) & (ay < half_w + FINGER_WIDTH)
    body &= (x > back - FINGER_WIDTH - approach_dist) & (x < np.asarray(depths))
    closing_region = (x > back) & (ay <= half_w)
    return body & ~closing_region


def gripper_box_corners(
    poses: np.ndarray, widths: np.ndarray, depths: np.ndarray, heights: np.ndarray | float = GRIPPER_HEIGHT,
    approach_dist: float = APPROACH_DIST,
) -> np.ndarray:
    """Corners (M, 3 boxes, 8, 3) of the gripper's boxes (left finger, right finger, base +
    approach column) for grasp poses (M, 4, 4): a box meets a half-space iff a corner does."""
    m = len(poses)
    w = np.broadcast_to(np.asarray(widths, dtype=np.float64), (m,))
    d = np.broadcast_to(np.asarray(depths, dtype=np.float64), (m,))
    h = np.broadcast_to(np.asarray(heights, dtype=np.float64), (m,))
    back = d - FINGER_LENGTH
    lo = np.stack(
        [
            np.stack([back, -w / 2 - FINGER_WIDTH, -h / 2], 1),
            np.stack([back, w / 2, -h / 2], 1),
            np.stack([back - FINGER_WIDTH - approach_dist, -w / 2 - FINGER_WIDTH, -h / 2], 1),
        ],
        1,
    )
    hi = np.stack(
        [
            np.stack([d, -w / 2, h / 2], 1),
            np.stack([d, w / 2 + FINGER_WIDTH, h / 2], 1),
            np.stack([back, w / 2 + FINGER_WIDTH, h / 2], 1),
        ],
        1,
    )
    bits = np.array([[(k >> i) & 1 for i in range(3)] for k in range(8)], dtype=np.float64)  # (8, 3)
    local = lo[:, :, None, :] + bits[None, None] * (hi - lo)[:, :, None, :]  # (M, 3, 8, 3)
    R, t = poses[:, :3, :3], poses[:, :3, 3]
    return np.einsum("mij,mbkj->mbki", R, local) + t[:, None, None, :]


#: No part of the gripper body is farther than this from the grasp centre (m):
#: sqrt(0.11^2 + 0.06^2 + 0.01^2) for depths >= 1 cm, rounded up.
GRIPPER_REACH = 0.136


def body_rays_collide(
    scene, translations: np.ndarray, rotations: np.ndarray, widths: np.ndarray, depths: np.ndarray
) -> np.ndarray:
    """(M,) bool: one of three segments inside the gripper body meets a mesh of ``scene``.

    The segments run backwards (along -approach) through the body: the approach axis from the base
    to the end of the approach column, and each finger's mid-line from its tip through the base.
    A surface crossing a segment, or a segment starting inside a mesh, is a collision for sure;
    the converse does not hold (see :func:`points_collide`).
    """
    t = np.asarray(translations, dtype=np.float64).reshape(-1, 3)
    R = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
    m = len(t)
    if m == 0:
        return np.zeros(0, bool)
    ax, ay = R[:, :, 0], R[:, :, 1]
    d = np.broadcast_to(np.asarray(depths, dtype=np.float64), (m,))[:, None]
    w = np.broadcast_to(np.asarray(widths, dtype=np.float64), (m,))[:, None]
    tip = t + d * ax
    base = tip - FINGER_LENGTH * ax
    off = (w / 2 + FINGER_WIDTH / 2) * ay
    origins = np.concatenate([base, tip - off, tip + off]).astype(np.float32)
    dirs = np.concatenate([-ax, -ax, -ax]).astype(np.float32)
    lengths = np.concatenate(
        [np.full(m, FINGER_WIDTH + APPROACH_DIST), np.full(2 * m, FINGER_LENGTH + FINGER_WIDTH + APPROACH_DIST)]
    )
    t_hit, _, _ = cast(scene, origins, dirs)
    return (t_hit <= lengths).reshape(3, m).any(0)


def points_collide(
    points: np.ndarray,
    translations: np.ndarray,
    rotations: np.ndarray,
    widths: np.ndarray,
    depths: np.ndarray,
    heights: np.ndarray | float = GRIPPER_HEIGHT,
    approach_dist: float = APPROACH_DIST,
    chunk: int = 2048,
) -> np.ndarray:
    """(M,) bool: any of ``points`` (N, 3) lies inside grasp m's gripper body (:func:`gripper_points_mask`).

    Grasps with no point near their body are culled with a KD-tree; the rest are tested densely
    per chunk (three matrix products give every point's grasp-frame coordinates), ordered
    spatially so that each chunk only meets the points within GRIPPER_REACH of its bounding box.
    """
    t = np.asarray(translations, dtype=np.float64).reshape(-1, 3)
    m = len(t)
    out = np.zeros(m, bool)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if m == 0 or len(pts) == 0:
        return out
    R = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
    w = np.broadcast_to(np.asarray(widths, dtype=np.float64), (m,))
    d = np.broadcast_to(np.asarray(depths, dtype=np.float64), (m,))
    h = np.broadcast_to(np.asarray(heights, dtype=np.float64), (m,))
    # Cull: the body lies inside spheres centred every 2 cm along the approach axis, radius
    # sqrt(1 cm^2 + (w/2 + F)^2 + (h/2)^2); a grasp with no point in any of them cannot collide.
    from scipy.spatial import cKDTree

    length = FINGER_LENGTH + FINGER_WIDTH + approach_dist
    steps = np.arange(0.0, length + 0.02, 0.02)
    radius = np.sqrt(0.01**2 + (w / 2 + FINGER_WIDTH) ** 2 + (h / 2) ** 2)
    centres = t[:, None, :] + (d[:, None] - length + steps[None, :])[..., None] * R[:, None, :, 0]
    dist, _ = cKDTree(pts).query(centres.reshape(-1, 3), k=1, distance_upper_bound=float(radius.max()), workers=-1)
    maybe = np.nonzero((dist.reshape(m, -1) < radius[:, None]).any(1))[0]
    if maybe.size == 0:
        return out
    cell = np.floor(t[maybe] / 0.05).astype(np.int64)
    order = maybe[np.lexsort((cell[:, 2], cell[:, 1], cell[:, 0]))]
    for s in range(0, len(order), chunk):
        idx = order[s : s + chunk]
        tc = t[idx]
        lo, hi = tc.min(0) - GRIPPER_REACH, tc.max(0) + GRIPPER_REACH
        near = pts[np.all((pts > lo) & (pts < hi), axis=1)]
        if len(near) == 0:
            continue
        Rc = R[idx].astype(np.float32)
        q = near.astype(np.float32)
        off = np.einsum("gj,gjc->gc", tc.astype(np.float32), Rc)  # t in each grasp's axes
        x = q @ Rc[:, :, 0].T - off[:, 0]
        y = q @ Rc[:, :, 1].T - off[:, 1]
        z = q @ Rc[:, :, 2].T - off[:, 2]
        inside = gripper_points_mask(x, y, z, w[idx].astype(np.float32), d[idx].astype(np.float32),
                                     h[idx].astype(np.float32), approach_dist)
        out[idx] = inside.any(0)
    return out


def boxes_below_plane(
    rotations: np.ndarray, translations: np.ndarray, widths: np.ndarray, depths: np.ndarray,
    plane: np.ndarray, heights: np.ndarray | float = GRIPPER_HEIGHT, approach_dist: float = APPROACH_DIST,
) -> np.ndarray:
    """(M,) bool: a gripper box (fingers, base + approach column) reaches the negative side of
    ``plane`` (a, b, c, d) with unit normal: a box's lowest value is n.centre + d - sum_k |n.axis_k| e_k."""
    R = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
    m = len(R)
    if m == 0:
        return np.zeros(0, bool)
    t = np.asarray(translations, dtype=np.float64).reshape(m, 3)
    n, off = np.asarray(plane[:3], dtype=np.float64), float(plane[3])
    w = np.broadcast_to(np.asarray(widths, dtype=np.float64), (m,))
    d = np.broadcast_to(np.asarray(depths, dtype=np.float64), (m,))
    h = np.broadcast_to(np.asarray(heights, dtype=np.float64), (m,))
    mloc = np.einsum("mji,j->mi", R, n)  # the normal in each grasp frame
    base_val = t @ n + off
    back = d - FINGER_LENGTH
    # (centre, half extents) of each box in the grasp frame
    boxes = [
        (np.stack([d - FINGER_LENGTH / 2, -(w / 2 + FINGER_WIDTH / 2), 0 * d], 1), np.stack([FINGER_LENGTH / 2 + 0 * d, FINGER_WIDTH / 2 + 0 * d, h / 2], 1)),
        (np.stack([d - FINGER_LENGTH / 2, w / 2 + FINGER_WIDTH / 2, 0 * d], 1), np.stack([FINGER_LENGTH / 2 + 0 * d, FINGER_WIDTH / 2 + 0 * d, h / 2], 1)),
        (np.stack([back - (FINGER_WIDTH + approach_dist) / 2, 0 * d, 0 * d], 1), np.stack([(FINGER_WIDTH + approach_dist) / 2 + 0 * d, w / 2 + FINGER_WIDTH, h / 2], 1)),
    ]
    out = np.zeros(m, bool)
    for centre, half in boxes:
        low = base_val + np.einsum("mi,mi->m", mloc, centre) - np.einsum("mi,mi->m", np.abs(mloc), half)
        out |= low < 0
    return out


def table_collides(poses_world: np.ndarray, widths: np.ndarray, depths: np.ndarray, table_z: float = 0.0) -> np.ndarray:
    """(M,) bool: a gripper box of world-frame grasp poses (M, 4, 4) dips below the table plane z = table_z."""
    poses_world = np.asarray(poses_world, dtype=np.float64)
    return boxes_below_plane(
        poses_world[:, :3, :3], poses_world[:, :3, 3], widths, depths, np.array([0.0, 0.0, 1.0, -table_z])
    )

__all__ = [
    "APPROACH_DIST",
    "GRIPPER_REACH",
    "body_rays_collide",
    "boxes_below_plane",
    "points_collide",
    "table_collides",
    "Contacts",
    "MAX_GRASP_WIDTH",
    "WIDTH_MARGIN",
    "cast",
    "closing_contacts",
    "contact_line_centres",
    "friction_score",
    "gripper_box_corners",
    "gripper_points_mask",
    "raycasting_scene",
]
