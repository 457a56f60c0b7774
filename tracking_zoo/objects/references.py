"""Reference grasps, for every dataset: contact points, presence and the frame-0 choice.

The rules are stated in ``docs/definitions.md`` ("Presence", "Reference grasps"): a target is
present when at least one of its two contacts is visible (inside the view and within
``PRESENCE_TOL`` of the first surface on its line of sight); ``moving_synth`` measures that on the
noise-free render, ``graspnet1b`` on the recorded depth (:func:`hits_from_depth`).
"""

from __future__ import annotations

import numpy as np

from ..conventions import PRESENCE_TOL, SAME_GRASP_DIST
from ..geometry import transform_points
from ..grasps import GraspGroup
CONTACT_MARGIN = 0.005  # m: rays towards the contacts start this far outside the open fingers


def contacts_in_object_frame(grasps: GraspGroup, mesh) -> np.ndarray:
    """Where the closing fingers touch the object: (M, 2, 3) in the object frame.

    grasps: in the object frame. From each open finger pad (t +- (w/2 + margin) y) a ray
    runs along the closing axis towards the centre; its first hit on the mesh is the contact.
    A ray that misses (not expected for labelled grasps) keeps the nominal pad centre.
    """
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.t.geometry.TriangleMesh(
            o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)), o3d.core.Tensor(np.asarray(mesh.faces, np.int32))
        )
    )
    t = grasps.translations
    y = grasps.rotation_matrices[:, :, 1]
    reach = grasps.widths / 2 + CONTACT_MARGIN
    out = np.zeros((len(grasps), 2, 3))
    for side, sign in enumerate((-1.0, 1.0)):
        start = t + sign * reach[:, None] * y
        direction = -sign * y
        rays = np.concatenate([start, direction], axis=1).astype(np.float32)
        hit = scene.cast_rays(o3d.core.Tensor(rays))["t_hit"].numpy().astype(np.float64)
        ok = np.isfinite(hit) & (hit <= 2 * reach)
        dist = np.where(ok, hit, CONTACT_MARGIN)
        out[:, side] = start + dist[:, None] * direction
    return out


def in_view(points_cam: np.ndarray, K: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(N,) bool: camera-frame points (N, 3) in front of the camera that project inside the image (width, height)."""
    p = np.asarray(points_cam, np.float64)
    W, H = size
    z = np.where(p[:, 2] > 1e-6, p[:, 2], np.nan)
    u = K[0, 0] * p[:, 0] / z + K[0, 2]
    v = K[1, 1] * p[:, 1] / z + K[1, 2]
    with np.errstate(invalid="ignore"):
        return (p[:, 2] > 1e-6) & (u >= 0) & (u < W) & (v >= 0) & (v < H)


def visible(points_cam: np.ndarray, hit_dist: np.ndarray, K: np.ndarray, size: tuple[int, int], tol: float = PRESENCE_TOL) -> np.ndarray:
    """(N,) bool: points (N, 3) inside the view and within ``tol`` of the first surface on their line of sight.

    hit_dist (N,): distance from the camera centre to the first rendered surface along the ray
    through each point (inf when the ray meets nothing); see :meth:`Renderer.first_hits`.
    """
    dist = np.linalg.norm(np.asarray(points_cam, np.float64), axis=1)
    with np.errstate(invalid="ignore"):
        return in_view(points_cam, K, size) & (np.abs(np.asarray(hit_dist, np.float64) - dist) <= tol)


def hits_from_depth(points_cam: np.ndarray, depth: np.ndarray, K: np.ndarray) -> np.ndarray:
    """First-surface distances (N,) along each point's ray, read from a depth map (H, W) at the point's pixel.

    For recorded data, where no renderer exists; depth 0 or inf means no surface.
    """
    p = np.asarray(points_cam, np.float64)
    H, W = depth.shape
    out = np.full(len(p), np.inf)
    ok = in_view(p, K, (W, H))
    u = np.floor(K[0, 0] * p[ok, 0] / p[ok, 2] + K[0, 2]).astype(np.int64)
    v = np.floor(K[1, 1] * p[ok, 1] / p[ok, 2] + K[1, 2]).astype(np.int64)
    d = depth[np.clip(v, 0, H - 1), np.clip(u, 0, W - 1)].astype(np.float64)
    d = np.where((d > 0) & np.isfinite(d), d, np.inf)
    out[ok] = d * np.linalg.norm(p[ok], axis=1) / p[ok, 2]
    return out


def presence(contacts_cam: np.ndarray, hit_dist: np.ndarray, K: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(M,) bool: a target is present when at least one of its two contacts (M, 2, 3) is visible.

    hit_dist (M, 2): first-surface distance along each contact's ray.
    """
    vis = visible(contacts_cam.reshape(-1, 3), np.asarray(hit_dist).reshape(-1), K, size).reshape(-1, 2)
    return vis.any(axis=1)


def contacts_in_camera(contacts_obj: np.ndarray, object_ids: np.ndarray, poses: dict[int, np.ndarray]) -> np.ndarray:
    """Move object-frame contacts (M, 2, 3) of targets on object_ids (M,) by camera-from-object poses."""
    out = np.zeros_like(contacts_obj, dtype=np.float64)
    for m, oid in enumerate(object_ids):
        out[m] = transform_points(poses[int(oid)], contacts_obj[m])
    return out


def choose_references(
    candidates: GraspGroup,
    present: np.ndarray,
    moving_ids: set[int],
    rng: np.random.Generator,
    num: int = 10,
    min_moving_share: float = 0.7,
    camera_axis: np.ndarray = np.array([0.0, 0.0, 1.0]),
) -> np.ndarray:
    """Indices into ``candidates`` (camera frame, object ids set) of up to ``num`` reference grasps.

    Kept: present in frame 0, approaching away from the camera (approach . camera_axis > 0, the
    official code's "no upward grasps"), at least SAME_GRASP_DIST apart in translation (stronger than
    NMS). Spread: round robin over the objects (moving ones first), at most
    floor((1 - min_moving_share) * num) on still objects; per object, a random one among its
    best-scoring remaining candidates.
    """
    approach = candidates.rotation_matrices[:, :, 0]
    ok = present & (approach @ camera_axis > 0)
    alive = ok.copy()
    oids = candidates.object_ids
    scores = candidates.scores
    t = candidates.translations
    objects = [int(o) for o in np.unique(oids[ok])]
    moving = [o for o in objects if o in moving_ids]
    still = [o for o in objects if o not in moving_ids]
    rng.shuffle(moving)
    rng.shuffle(still)
    order = moving + still
    still_quota = int(np.floor((1.0 - min_moving_share) * num + 1e-9))
    chosen: list[int] = []
    n_still = 0
    while len(chosen) < num:
        progress = False
        for o in order:
            if len(chosen) >= num:
                break
            if o not in moving_ids and n_still >= still_quota:
                continue
            idx = np.nonzero(alive & (oids == o))[0]
            if idx.size == 0:
                continue
            best = idx[np.isclose(scores[idx], scores[idx].max())]
            pick = int(rng.choice(best))
            chosen.append(pick)
            n_still += o not in moving_ids
            alive &= np.linalg.norm(t - t[pick], axis=1) >= SAME_GRASP_DIST
            progress = True
        if not progress:
            break
    return np.asarray(chosen, dtype=np.int64)
