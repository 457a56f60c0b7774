"""Geometric refinement (``tracker.refiner.kind=geometry``; not in the paper): a learned local registration.

The memory refiner (``refine.py``) sees grasp features only, never where the output sits
against the target's reference surroundings, and learned no correction. This refiner
sees exactly that: the points of the reference frame within ``align_radius`` of the
target's reference grasp (the table plane removed, as ``align.py`` keeps them),
expressed in that grasp's frame, and this frame's points within ``CUR_RADIUS`` of the
output, expressed in the output's frame. Were the output right, the two crops would
overlap. The network matches them point to point (edge-convolution descriptors, one
cross-attention layer, soft correspondences with an inlier weight per point) and the
weighted Kabsch fit of those matches (roma) is the correction in the output's frame;
it is applied ``iterations`` times, each on a fresh crop. Trained on the training
stream's ground truth (``geo_refine_train.py``), frozen at tracking time; the inputs are
the tracker's own (clouds, its output, its reference), never ground truth.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from .encoder import gather


CUR_RADIUS = 0.09  # m; the current crop: the reference crop's 6 cm plus the largest error it corrects
POINTS = 128  # points per crop


K_NEIGHBOURS = 8  # the edge convolution's neighbours


class _PointFeatures(nn.Module):
    """points (B, N, 3) -> per-point descriptors (B, N, dim): an edge convolution over each point's
    K_NEIGHBOURS nearest (its local shape), joined with the crop's pooled code."""

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.edge = nn.Sequential(nn.Linear(6, 64), nn.ReLU(inplace=True), nn.Linear(64, 64), nn.ReLU(inplace=True))
        self.point = nn.Sequential(nn.Linear(128, 128), nn.ReLU(inplace=True), nn.Linear(128, dim))

    def forward(self, pts: torch.Tensor) -> torch.Tensor:
        x = pts / CUR_RADIUS
        # topk over the full distances, not encoder.knn's KD-tree: the crops repeat points, and the
        # shipped weights were trained with topk's choice among tied neighbours
        idx = torch.cdist(x, x).topk(K_NEIGHBOURS, largest=False).indices  # (B, N, k)
        nb = gather(x, idx)  # (B, N, k, 3)
        centre = x[:, :, None].expand_as(nb)
        e = self.edge(torch.cat([centre, nb - centre], -1)).max(2).values  # (B, N, 64)
        return self.point(torch.cat([e, e.max(1, keepdim=True).values.expand_as(e)], -1))


class GeoRefiner(nn.Module):
    """forward(ref (B, N, 3), cur (B, N, 3)) -> (R (B, 3, 3), t (B, 3), scores (B, N, N), inlier logits (B, N)).

    ref: the target's reference crop in its reference grasp's frame; cur: this frame's crop in the
    output's frame (m). Per-point descriptors of both crops (one encoder), one cross-attention layer
    each way (``attention.AttentionLayer``), soft correspondences (each reference point's softmax
    over the current points, scores (B, N, N)), and the rigid motion that best carries the reference
    points onto their soft matches, weighted by each point's inlier probability (Kabsch, roma). That
    motion is the correction: the corrected output is ``output @ make_pose(R, t)``.
    """

    def __init__(self, width: int = 64) -> None:
        super().__init__()
        from .attention import AttentionLayer

        self.width = width
        self.encoder = _PointFeatures(width)
        self.cross = AttentionLayer(width, 4)
        self.inlier = nn.Linear(width, 1)

    def forward(self, ref: torch.Tensor, cur: torch.Tensor, ref_code: torch.Tensor | None = None):
        """ref_code (B, N, width): ref's per-point descriptors (``self.encoder(ref)``) when known already
        (a target's reference crop is the same in every frame); each crop's are its own alone."""
        import roma

        a, b = self.encoder(torch.cat([ref, cur])).chunk(2) if ref_code is None else (ref_code, self.encoder(cur))
        a, b = self.cross(a, b), self.cross(b, a)
        S = a @ b.transpose(1, 2) / self.width**0.5  # (B, N, N)
        matched = S.softmax(-1) @ cur  # (B, N, 3)
        logits = self.inlier(a)[..., 0]
        w = torch.sigmoid(logits) + 1e-4
        R, t = roma.rigid_points_registration(ref, matched, weights=w / w.sum(-1, keepdim=True))
        return R, t, S, logits


def crop_in_frame(points: np.ndarray, pose: np.ndarray, radius: float, n: int, rng: np.random.Generator) -> np.ndarray | None:
    """The points (N, 3) within radius m of pose's (4, 4) centre, in pose's frame, n of them drawn
    (with repetition when fewer): (n, 3) float32; None with fewer than 10 in reach."""
    local = (np.asarray(points, dtype=np.float64) - pose[:3, 3]) @ pose[:3, :3]
    local = local[np.linalg.norm(local, axis=1) <= radius]
    if len(local) < 10:
        return None
    return local[rng.choice(len(local), n, replace=len(local) < n)].astype(np.float32)


def load_geo_refiner(path, key: str) -> GeoRefiner:
    """The trained refiner at ``path`` (weights + manifest, verified), in eval mode; a missing file
    is a CheckpointError naming ``key`` and the command that trains one."""
    from tracking_zoo.errors import CheckpointError

    from .checkpoint import load_checkpoint

    if not path.is_file():
        raise CheckpointError(f"{key}: {path} does not exist (train one with python -m tz_gnn.geo_refine_train)")
    payload, _ = load_checkpoint(path)
    net = GeoRefiner(**payload.get("arch", {}))
    net.load_state_dict(payload["state_dict"])
    return net.eval()


FIT_DIST = 0.005  # m; a refined output's fit: the share of its reference crop within this of the cloud


class GeometricRefinement:
    """The refiner applied to a tracker's outputs.

    net: a trained :class:`GeoRefiner`; ref_crops: per target its reference crop (n, 3) in its
    reference grasp's frame, or None (too few points: that target is left as it is); iterations:
    corrections per frame. Each output is refined from itself and from its gripper flip (the same
    grasp; the refiner is trained on errors up to 60 deg) and the result whose reference crop fits
    the cloud better is kept.
    """

    def __init__(self, net: GeoRefiner, ref_crops: list, iterations: int, device) -> None:
        self.net, self.ref_crops, self.iterations, self.device = net, ref_crops, iterations, device
        with torch.inference_mode():  # the reference crops' descriptors, once for the sequence
            self.ref_codes = [None if c is None else net.encoder(torch.as_tensor(c[None], device=device))[0]
                              for c in ref_crops]

    def __call__(self, points: np.ndarray, ks: np.ndarray, poses: np.ndarray, seed: int) -> np.ndarray:
        """The outputs poses (F, 4, 4) of targets ks (F,) corrected against points (N, 3) (this frame's
        cloud without the table, reference camera's frame); seed fixes the crops' draws."""
        from scipy.spatial import cKDTree

        from tracking_zoo.geometry import flip_grasp_rotation

        rng = np.random.default_rng(seed)
        poses = np.asarray(poses, dtype=np.float64)
        ok = [j for j, k in enumerate(ks) if self.ref_crops[k] is not None]
        out = poses.copy()
        if not ok or len(points) < 10:
            return out
        flipped = poses[ok].copy()
        flipped[:, :3, :3] = flip_grasp_rotation(flipped[:, :3, :3])
        starts = np.concatenate([poses[ok], flipped])
        refs = [self.ref_crops[ks[j]] for j in ok] * 2
        done = self._iterate(points, refs, [self.ref_codes[ks[j]] for j in ok] * 2, starts, rng)
        tree = cKDTree(points)
        fit = np.array([(tree.query(r.astype(np.float64) @ P[:3, :3].T + P[:3, 3], distance_upper_bound=FIT_DIST)[0]
                         <= FIT_DIST).mean() for r, P in zip(refs, done)])
        n = len(ok)
        out[ok] = np.where((fit[n:] > fit[:n])[:, None, None], done[n:], done[:n])
        return out

    def _iterate(self, points: np.ndarray, refs: list, codes: list, poses: np.ndarray,
                 rng: np.random.Generator) -> np.ndarray:
        """poses (F, 4, 4) after ``iterations`` corrections (an output without points in reach stays);
        refs: their reference crops (n, 3), codes: those crops' descriptors (n, width)."""
        out = poses.copy()
        for _ in range(self.iterations):
            rows, curs = [], []
            for j in range(len(out)):
                cur = crop_in_frame(points, out[j], CUR_RADIUS, POINTS, rng)
                if cur is not None:
                    rows.append(j)
                    curs.append(cur)
            if not rows:
                break
            with torch.inference_mode():
                R, t = self.net(torch.as_tensor(np.stack([refs[j] for j in rows]), device=self.device),
                                torch.as_tensor(np.stack(curs), device=self.device),
                                torch.stack([codes[j] for j in rows]))[:2]
            D = np.tile(np.eye(4), (len(rows), 1, 1))
            D[:, :3, :3], D[:, :3, 3] = R.double().cpu().numpy(), t.double().cpu().numpy()
            out[rows] = out[rows] @ D
        return out


__all__ = ["CUR_RADIUS", "GeoRefiner", "GeometricRefinement", "POINTS", "crop_in_frame", "load_geo_refiner"]
