"""Validation AP during training, graspnetAPI-style, with grasp quality looked up in the dense labels.

AP = precision@k averaged over k = 1..50 and mu in FRICTION_COEFFS after NMS
(graspnetAPI's definition); AP at one mu is that mu's slice. graspnetAPI scores
each predicted grasp with a force-closure test on the meshes; the training loop
instead looks the grasp up in the object's dense label lattice: the nearest
grasp point (within 1 cm), nearest view (within 15 deg), nearest in-plane angle
(within 15 deg, up to the gripper flip) and the predicted depth; the grasp
scores that cell's mu (table collision included) when its predicted width is at
least the label width, else it fails. This is a proxy used only to pick the
checkpoint; the project's detector evaluation gives the reported AP.
"""

from __future__ import annotations

import numpy as np

from tracking_zoo.conventions import FRICTION_COEFFS
from tracking_zoo.geometry import invert_pose
from tracking_zoo.grasps import GraspGroup

from .data import ObjectTable, table_collision_at
from .views import grasp_views

TOP_K = 50
POINT_GATE = 0.01
ANGLE_GATE = np.deg2rad(15.0)


def label_mu(grasps: GraspGroup, tables: list[ObjectTable], poses: list[np.ndarray], camera_pose: np.ndarray) -> np.ndarray:
    """(M,) mu of each grasp from the dense labels (-1 = fails or unmatched); see the module docstring."""
    from scipy.spatial import cKDTree

    m = len(grasps)
    best = np.full(m, -1.0)
    if m == 0:
        return best
    views = grasp_views(tables[0].mu.shape[1]) if tables else None
    best_dist = np.full(m, np.inf)
    for t, pose in zip(tables, poses):
        inv = invert_pose(pose)
        c = grasps.translations @ inv[:3, :3].T + inv[:3, 3]
        dist, p = cKDTree(t.points).query(c)
        closer = (dist < POINT_GATE) & (dist < best_dist)
        if not closer.any():
            continue
        R = np.einsum("ij,njk->nik", inv[:3, :3], grasps.rotation_matrices)  # object-frame rotations
        view = -R[:, :, 0]
        v = np.argmax(view @ views.T, axis=1)
        view_ok = np.arccos(np.clip(np.sum(view * views[v], 1), -1, 1)) < ANGLE_GATE
        lattice = t.rotations[v]  # (M, A, 3, 3)
        # closing-axis angle to each lattice angle, up to the flip (y and -y are the same grasp)
        cosy = np.abs(np.einsum("nk,nak->na", R[:, :, 1], lattice[:, :, :, 1]))
        a = np.argmax(cosy, 1)
        ang_ok = np.arccos(np.clip(cosy[np.arange(m), a], -1, 1)) < ANGLE_GATE
        d = np.argmin(np.abs(grasps.depths[:, None] - t.depths[None]), 1)
        collide = table_collision_at(t, pose, camera_pose, (p, v, a, d))
        mu = np.where(collide, 0.0, t.mu[p, v, a, d])
        wide_enough = grasps.widths + 1e-3 >= t.widths[p, v, a, d]
        score = np.where((mu > 0) & view_ok & ang_ok & wide_enough, mu, -1.0)
        best = np.where(closer, score, best)
        best_dist = np.where(closer, dist, best_dist)
    return best


def precision_table(mus: np.ndarray) -> np.ndarray:
    """mu of the ranked grasps (K,) -> precision (TOP_K, len(FRICTION_COEFFS)) for k = 1..TOP_K (missing count as fails)."""
    padded = np.full(TOP_K, -1.0)
    padded[: min(TOP_K, len(mus))] = mus[:TOP_K]
    ks = np.arange(1, TOP_K + 1)[:, None]
    ok = (padded[:, None] > 0) & (padded[:, None] <= np.array(FRICTION_COEFFS)[None] + 1e-6)
    return np.cumsum(ok, axis=0) / ks


def average_precision(tables: list[np.ndarray]) -> dict[str, float]:
    """Per-frame precision tables -> {"ap", "ap_mu04", "ap_mu08"} (means over frames, k and mu)."""
    if not tables:
        return {"ap": 0.0, "ap_mu04": 0.0, "ap_mu08": 0.0}
    p = np.mean(tables, axis=0)  # (K, F)
    col = {f: i for i, f in enumerate(FRICTION_COEFFS)}
    return {"ap": float(p.mean()), "ap_mu04": float(p[:, col[0.4]].mean()), "ap_mu08": float(p[:, col[0.8]].mean())}
