"""Dense GraspNet-style grasp labels for one object, computed from its mesh and cached.

Candidates are the product of P grasp points sampled on the surface, V approach views on
graspnet's Fibonacci lattice (approach = -view), A in-plane angles in [0, pi) and D depths.
For each candidate: the two contacts (ray casting, :func:`.contacts.closing_contacts`, the
fingers starting fully open at 10 cm), the opening width (contact distance + a clearance),
the force-closure score (the smallest mu in FRICTION_COEFFS passing the antipodal test, -1 if
none, or if the opening would exceed 10 cm) and, for candidates that score, whether the gripper
body collides with the object (points sampled every ~5 mm on the surface inside the fingers,
base or approach column).

Labels are cached under ``$TRACKING_ZOO_DATA/objects/annotations/<mesh-hash>-<settings-hash>.npz``.
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..conventions import FRICTION_COEFFS, GRIPPER_HEIGHT, MAX_GRASP_WIDTH
from ..grasps import GraspGroup
from ..paths import data_root
from .contacts import (
    GRIPPER_REACH,
    WIDTH_MARGIN,
    body_rays_collide,
    closing_contacts,
    friction_score,
    raycasting_scene,
)
from ..threads import single_blas_thread
from .library import ObjectModel, mesh_hash

#: Bump when the labelling rule changes: old cache files are then ignored.
ANNOTATION_VERSION = 1
#: Spacing of the surface points used for the gripper collision check (m).
COLLISION_SPACING = 0.006

#: Width labels are stored in units of 10 micrometres (uint16).
_WIDTH_UNIT = 1e-5


@dataclass(frozen=True)
class AnnotationSettings:
    """Sizes of the candidate lattice (GraspNet's defaults) and the depths in m."""

    num_points: int = 300
    num_views: int = 300
    num_angles: int = 12
    depths: tuple[float, ...] = (0.01, 0.02, 0.03, 0.04)

    def key(self) -> str:
        """Short hash of the settings and the labelling rule version (cache key)."""
        text = repr((ANNOTATION_VERSION, sorted(asdict(self).items()), WIDTH_MARGIN, COLLISION_SPACING))
        return hashlib.sha256(text.encode()).hexdigest()[:12]


@dataclass(frozen=True, eq=False)
class ObjectAnnotation:
    """Dense labels in the object frame (GraspNet layout).

    points (P, 3) float32 grasp points on the surface; views (V, 3) unit view directions
    (approach = -view); angles (A,) rad; depths (D,) m; widths (P, V, A, D) float32 m (0 where
    the fingers find no contact pair); scores (P, V, A, D) float32, the smallest passing mu or -1;
    collision (P, V, A, D) bool, the gripper body meets the object (evaluated where scores > 0,
    False elsewhere). ``seconds``: time the labelling took (0 when read from the cache).
    """

    points: np.ndarray
    views: np.ndarray
    angles: np.ndarray
    depths: np.ndarray
    widths: np.ndarray
    scores: np.ndarray
    collision: np.ndarray
    seconds: float = 0.0

    @property
    def num_candidates(self) -> int:
        """P * V * A * D."""
        return int(self.scores.size)

    def rotations(self) -> np.ndarray:
        """(V, A, 3, 3) grasp rotations of the lattice."""
        return view_angle_rotations(-self.views, self.angles)

    def grasps(self, max_mu: float | None = None) -> GraspGroup:
        """Collision-free force-closure candidates (mu <= max_mu if given) as a GraspGroup in the
        object frame; score = 1.1 - mu (graspnetAPI's ``loadGrasp`` convention), object id -1."""
        ok = (self.scores > 0) & ~self.collision
        if max_mu is not None:
            ok &= self.scores <= max_mu + 1e-6
        p, v, a, d = np.nonzero(ok)
        R = self.rotations()[v, a]
        return GraspGroup.from_parts(
            R,
            self.points[p],
            scores=1.1 - self.scores[ok].astype(np.float64),
            widths=self.widths[ok],
            heights=GRIPPER_HEIGHT,
            depths=self.depths[d],
        )


def fibonacci_views(n: int) -> np.ndarray:
    """(n, 3) unit view directions on graspnet's Fibonacci lattice (``generate_grasp_views``)."""
    phi = (np.sqrt(5) - 1) / 2
    i = np.arange(n)
    z = (2 * i + 1) / n - 1
    r = np.sqrt(1 - z**2)
    return np.stack([r * np.cos(2 * np.pi * i * phi), r * np.sin(2 * np.pi * i * phi), z], 1)


def view_angle_rotations(approach: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(V, A, 3, 3) rotations as graspnet's ``batch_viewpoint_params_to_matrix``.

    x = approach; y = (-a_y, a_x, 0) normalised ((0, 1, 0) when a is vertical); z = x cross y;
    R = [x y z] @ Rx(angle).
    """
    ax = np.asarray(approach, dtype=np.float64)
    ax = ax / np.linalg.norm(ax, axis=1, keepdims=True)
    ay = np.stack([-ax[:, 1], ax[:, 0], np.zeros(len(ax))], 1)
    norm = np.linalg.norm(ay, axis=1)
    ay[norm == 0] = (0.0, 1.0, 0.0)
    ay /= np.linalg.norm(ay, axis=1, keepdims=True)
    az = np.cross(ax, ay)
    R2 = np.stack([ax, ay, az], axis=-1)  # (V, 3, 3), columns x y z
    c, s = np.cos(angles), np.sin(angles)
    R1 = np.zeros((len(angles), 3, 3))
    R1[:, 0, 0] = 1
    R1[:, 1, 1], R1[:, 1, 2], R1[:, 2, 1], R1[:, 2, 2] = c, -s, s, c
    return np.einsum("vij,ajk->vaik", R2, R1)


def sample_grasp_points(mesh, n: int) -> np.ndarray:
    """(n, 3) float32 points spread evenly on the surface (seeded samples + farthest-point sampling)."""
    import open3d as o3d
    import trimesh

    dense, _ = trimesh.sample.sample_surface(mesh, max(20 * n, 2000), seed=1)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(dense))
    return np.asarray(pcd.farthest_point_down_sample(n).points, dtype=np.float32)


def collision_points(mesh, spacing: float = COLLISION_SPACING) -> np.ndarray:
    """(N, 3) float32 surface points about ``spacing`` apart (first sample per voxel)."""
    import trimesh

    count = int(np.ceil(4 * mesh.area / spacing**2))
    pts, _ = trimesh.sample.sample_surface(mesh, count, seed=2)
    keys = np.floor(pts / spacing).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return pts[np.sort(first)].astype(np.float32)


def _object_collisions(
    cpts: np.ndarray, p: np.ndarray, R: np.ndarray, widths: np.ndarray, depths: np.ndarray
) -> np.ndarray:
    """(K, D) bool: does the gripper at point p (3,), rotations R (K, 3, 3), widths (K, D), depths (D,)
    contain any of the collision points cpts (N, 3)? Dense over (N, K): three matrix products give
    the grasp-frame coordinates of every (point, rotation) pair."""
    from ..conventions import FINGER_LENGTH, FINGER_WIDTH
    from .contacts import APPROACH_DIST

    q = (cpts - p).astype(np.float32)
    q = q[np.einsum("ij,ij->i", q, q) < GRIPPER_REACH**2]
    out = np.zeros(widths.shape, dtype=bool)
    if len(q) == 0:
        return out
    Rt = np.ascontiguousarray(R.transpose(2, 1, 0), dtype=np.float32)  # Rt[c] = R[:, :, c].T, (3, K)
    X = q @ Rt[0]
    Y = np.abs(q @ Rt[1])
    slab = np.abs(q @ Rt[2]) < GRIPPER_HEIGHT / 2
    for j, d in enumerate(depths):
        outer = widths[:, j] / 2 + FINGER_WIDTH
        back = d - FINGER_LENGTH
        body = slab & (Y < outer) & (X > back - FINGER_WIDTH - APPROACH_DIST) & (X < d)
        body &= (X <= back) | (Y > outer - FINGER_WIDTH)  # not in the closing region
        out[:, j] = body.any(0)
    return out


def gripper_collisions(
    scene, cpts: np.ndarray, points: np.ndarray, R: np.ndarray, widths: np.ndarray, todo: np.ndarray,
    depths: np.ndarray,
) -> np.ndarray:
    """(P, V, A, D) bool collisions of the lattice's gripper with one object, for the candidates in ``todo``.

    Two stages, both exact for what they report: (1) three rays per candidate along segments that lie
    inside the gripper body (the base/approach axis and each finger's axis, continued through the base)
    -- the object's surface crossing one, or a segment starting inside the object, is a collision; (2)
    for candidates no ray flagged, the surface points inside the gripper body (:func:`_object_collisions`).
    """
    P, V, A, D = todo.shape
    collision = np.zeros(todo.shape, bool)
    p, v, a, d = np.nonzero(todo)
    if p.size == 0:
        return collision
    ray_hit = body_rays_collide(scene, points[p], R[v, a], widths[p, v, a, d], depths[d])
    collision[p[ray_hit], v[ray_hit], a[ray_hit], d[ray_hit]] = True

    rest = np.zeros(todo.shape, bool)
    rest[p[~ray_hit], v[~ray_hit], a[~ray_hit], d[~ray_hit]] = True
    Rf = R.reshape(V * A, 3, 3)
    for i in np.nonzero(rest.any((1, 2, 3)))[0]:
        flat_rest = rest[i].reshape(V * A, D)
        cols = np.nonzero(flat_rest.any(1))[0]
        hits = _object_collisions(cpts, points[i], Rf[cols], widths[i].reshape(V * A, D)[cols], depths)
        flat = collision[i].reshape(V * A, D)
        flat[cols] |= hits & flat_rest[cols]
    return collision


def compute_annotation(obj: ObjectModel, settings: AnnotationSettings = AnnotationSettings()) -> ObjectAnnotation:
    """Label every candidate of ``obj`` (no cache). Vectorised over views, angles and depths."""
    start = time.perf_counter()
    mesh = obj.mesh
    P, V, A = settings.num_points, settings.num_views, settings.num_angles
    depths = np.asarray(settings.depths, dtype=np.float32)
    D = len(depths)
    points = sample_grasp_points(mesh, P)
    views = fibonacci_views(V).astype(np.float32)
    angles = (np.arange(A) * np.pi / A).astype(np.float32)
    R = view_angle_rotations(-views, angles).astype(np.float32)  # (V, A, 3, 3)
    approach = R[:, 0, :, 0]  # (V, 3): x does not depend on the angle
    closing = R[..., 1]  # (V, A, 3)
    scene = raycasting_scene([mesh])
    cpts = collision_points(mesh)

    widths = np.zeros((P, V, A, D), np.float32)
    scores = np.full((P, V, A, D), -1.0, np.float32)
    collision = np.zeros((P, V, A, D), bool)
    chunk = max(1, (1 << 20) // (V * A * D))
    for s in range(0, P, chunk):
        p = points[s : s + chunk]  # (c, 3)
        c = len(p)
        centres = p[:, None, None, None, :] + (depths[None, None, None, :, None] / 2) * approach[None, :, None, None, :]
        centres = np.broadcast_to(centres, (c, V, A, D, 3))
        ydir = np.broadcast_to(closing[None, :, :, None, :], (c, V, A, D, 3))
        con = closing_contacts(scene, centres.reshape(-1, 3), ydir.reshape(-1, 3), MAX_GRASP_WIDTH)
        # The gripper is centred on the grasp point: it must open wide enough around it for both
        # contacts (plus clearance); an off-centre grasp pushes the object to the other finger.
        w = con.span + WIDTH_MARGIN
        ok = con.valid & (w <= MAX_GRASP_WIDTH + 1e-6)
        widths[s : s + c] = np.where(con.valid, w, 0).reshape(c, V, A, D)
        scores[s : s + c] = np.where(ok, friction_score(con.mu), -1).reshape(c, V, A, D)
    # Store widths at the cache's resolution so fresh and cached labels are identical.
    widths = np.round(widths / _WIDTH_UNIT).astype(np.uint16).astype(np.float32) * np.float32(_WIDTH_UNIT)

    collision = gripper_collisions(scene, cpts, points, R, widths, scores > 0, depths)
    return ObjectAnnotation(
        points, views, angles, depths, widths, scores, collision, seconds=time.perf_counter() - start
    )


def cache_path(obj: ObjectModel, settings: AnnotationSettings) -> Path:
    """Where the labels of ``obj`` under ``settings`` are cached."""
    return data_root() / "objects" / "annotations" / f"{mesh_hash(obj)}-{settings.key()}.npz"


def _save(path: Path, ann: ObjectAnnotation) -> None:
    coeffs = np.asarray(FRICTION_COEFFS, dtype=np.float32)
    score_idx = np.where(ann.scores > 0, np.searchsorted(coeffs, ann.scores - 1e-6), -1).astype(np.int8)
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(
            tmp,
            points=ann.points, views=ann.views, angles=ann.angles, depths=ann.depths,
            widths=np.round(ann.widths / _WIDTH_UNIT).astype(np.uint16),
            score_idx=score_idx,
            collision=np.packbits(ann.collision.reshape(-1)),
            seconds=np.float64(ann.seconds),
        )


def _load(path: Path) -> ObjectAnnotation | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            idx = z["score_idx"]
            coeffs = np.asarray(FRICTION_COEFFS, dtype=np.float32)
            scores = np.where(idx >= 0, coeffs[np.clip(idx, 0, len(coeffs) - 1)], -1.0).astype(np.float32)
            shape = idx.shape
            collision = np.unpackbits(z["collision"], count=int(np.prod(shape))).astype(bool).reshape(shape)
            return ObjectAnnotation(
                z["points"], z["views"], z["angles"], z["depths"],
                z["widths"].astype(np.float32) * np.float32(_WIDTH_UNIT), scores, collision,
            )
    except (OSError, ValueError, KeyError, EOFError):
        return None  # missing or corrupt: recompute


def annotate(obj: ObjectModel, settings: AnnotationSettings = AnnotationSettings()) -> ObjectAnnotation:
    """Labels of ``obj`` from the cache, computing and caching them (atomic write) on a miss."""
    path = cache_path(obj, settings)
    if path.exists():
        ann = _load(path)
        if ann is not None:
            return ann
    with single_blas_thread():
        ann = compute_annotation(obj, settings)
    _save(path, ann)
    return ann


def annotate_set(objs: list[ObjectModel], settings: AnnotationSettings = AnnotationSettings()) -> dict[str, ObjectAnnotation]:
    """Labels of every object, by name, with a progress bar."""
    from ..progress import track

    return {o.name: annotate(o, settings) for o in track(objs, "annotating objects", total=len(objs))}
