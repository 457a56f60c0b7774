"""Training labels: graspnet-baseline's ``process_grasp_labels`` and ``match_grasp_view_and_label``.

Dense per-object labels (grasp points in the object frame with a score per
view x angle x depth) are moved into the camera frame with the object's pose;
each object's views are re-indexed to the template views (for every template
view, the nearest rotated view) and every seed takes the labels of the nearest
grasp point over all objects (no distance gate), as in the official code.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from tracking_zoo.conventions import MAX_GRASP_WIDTH

from . import NetConfig
from .views import grasp_views, viewpoint_to_matrix


@dataclass
class ObjectLabels:
    """Dense labels of one object in one scene.

    points (P, 3) grasp points, object frame; pose (4, 4) camera-from-object;
    scores (P, V, A, D) friction coefficient mu of each grasp (lower is better),
    0 where the grasp fails or collides; widths (P, V, A, D) m;
    tolerance (P, V, A, D) m (see :func:`tz_graspnet.data.tolerance_labels`).
    All float32 tensors.
    """

    points: torch.Tensor
    pose: torch.Tensor
    scores: torch.Tensor
    widths: torch.Tensor
    tolerance: torch.Tensor


@dataclass
class SceneLabels:
    """Labels of one training cloud: objectness (N,) int64 per input point and the objects' labels."""

    objectness: torch.Tensor
    objects: list[ObjectLabels]


def _nearest(query: torch.Tensor, ref: torch.Tensor) -> torch.Tensor:
    """Index (Q,) of the nearest ref row (R, 3) for each query row (Q, 3) (graspnet's knn k=1)."""
    return torch.cdist(query, ref, compute_mode="donot_use_mm_for_euclid_dist").argmin(dim=1)


def process_grasp_labels(out: dict, labels: list[SceneLabels], cfg: NetConfig) -> dict:
    """Add per-seed labels to the end points ``out`` (needs ``fp2_xyz`` (B, Ns, 3)).

    Adds ``batch_grasp_point`` (B, Ns, 3), ``batch_grasp_view_rot`` (B, Ns, V, 3, 3),
    ``batch_grasp_label`` (B, Ns, V, A, D) (log(u_max / mu) where valid and width <= 0.1 m,
    else 0), ``batch_grasp_width``, ``batch_grasp_tolerance`` (B, Ns, V, A, D),
    ``batch_grasp_view_label`` (B, Ns, V) (max over A x D) and ``objectness_label`` (B, N).
    """
    seeds = out["fp2_xyz"]
    device = seeds.device
    b, ns, _ = seeds.shape
    v, a, d = cfg.num_views, cfg.num_angles, cfg.num_depths
    views = torch.from_numpy(grasp_views(v)).to(device)
    views_rot = viewpoint_to_matrix(-views, torch.zeros(v, device=device))  # (V, 3, 3)
    pts_b, rot_b, lab_b, wid_b, tol_b = [], [], [], [], []
    for i in range(b):
        pts, rots, labs, wids, tols = [], [], [], [], []
        for obj in labels[i].objects:
            R, t = obj.pose[:3, :3].to(device), obj.pose[:3, 3].to(device)
            pts.append(obj.points.to(device) @ R.T + t)
            view_inds = _nearest(views, views @ R.T)  # template view -> the object's nearest rotated view
            rots.append((R @ views_rot)[view_inds])  # (V, 3, 3)
            labs.append(obj.scores.to(device)[:, view_inds])
            wids.append(obj.widths.to(device)[:, view_inds])
            tols.append(obj.tolerance.to(device)[:, view_inds])
        if not pts:  # no labelled object: every seed gets zero labels
            pts_b.append(seeds[i].detach().clone())
            rot_b.append(views_rot[None].expand(ns, -1, -1, -1))
            zeros = torch.zeros(ns, v, a, d, device=device)
            lab_b.append(zeros), wid_b.append(zeros), tol_b.append(zeros)
            continue
        owner = torch.cat([torch.full((len(p),), k, device=device) for k, p in enumerate(pts)])
        all_pts = torch.cat(pts)
        nn_inds = _nearest(seeds[i].detach(), all_pts)  # each seed -> nearest grasp point
        pts_b.append(all_pts[nn_inds])
        rot_b.append(torch.stack(rots)[owner[nn_inds]])
        lab_b.append(torch.cat(labs)[nn_inds])
        wid_b.append(torch.cat(wids)[nn_inds])
        tol_b.append(torch.cat(tols)[nn_inds])
    label = torch.stack(lab_b)
    width = torch.stack(wid_b)
    mask = (label > 0) & (width <= MAX_GRASP_WIDTH)
    u_max = label.max().clamp(min=1e-6)
    label = torch.where(mask, torch.log(u_max / label.clamp(min=1e-6)), torch.zeros_like(label))
    out["batch_grasp_point"] = torch.stack(pts_b)
    out["batch_grasp_view_rot"] = torch.stack(rot_b)
    out["batch_grasp_label"] = label
    out["batch_grasp_width"] = width
    out["batch_grasp_tolerance"] = torch.stack(tol_b)
    out["batch_grasp_view_label"] = label.reshape(b, ns, v, a * d).max(dim=-1).values
    out["objectness_label"] = torch.stack([s.objectness.to(device) for s in labels])
    return out


def match_grasp_view_and_label(out: dict) -> tuple[torch.Tensor, dict]:
    """Pick each seed's labels at its predicted top view.

    Returns the matched template rotations (B, Ns, 3, 3) and ``out`` with
    ``batch_grasp_score``, ``batch_grasp_width_top``, ``batch_grasp_tolerance_top`` (B, Ns, A, D).
    """
    top = out["grasp_top_view_inds"]  # (B, Ns)
    b, ns = top.shape
    bi = torch.arange(b, device=top.device)[:, None]
    si = torch.arange(ns, device=top.device)[None]
    rot = out["batch_grasp_view_rot"][bi, si, top]
    out["batch_grasp_score"] = out["batch_grasp_label"][bi, si, top]
    out["batch_grasp_width_top"] = out["batch_grasp_width"][bi, si, top]
    out["batch_grasp_tolerance_top"] = out["batch_grasp_tolerance"][bi, si, top]
    return rot, out


def numpy_labels_to_torch(points: np.ndarray, pose: np.ndarray, scores: np.ndarray, widths: np.ndarray,
                          tolerance: np.ndarray) -> ObjectLabels:
    """Build :class:`ObjectLabels` from numpy arrays (shapes as documented there)."""
    f = lambda x: torch.from_numpy(np.ascontiguousarray(x, dtype=np.float32))  # noqa: E731
    return ObjectLabels(f(points), f(pose), f(scores), f(widths), f(tolerance))
