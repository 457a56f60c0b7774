"""The paper's pipeline (``tracker.pipeline=pick``, sections 4.2-4.3): each target's best-matching detection.

Every frame the GNN matches the reference side (targets + reference-frame context;
with ``pick.match_to=previous`` each target's previous pick and the previous frame's
detections) against all kept detections, S = <f1, f2> / d. With
``match_to=follow`` each target's reference side gets the pose code of its last
output, as the hybrid places it (``core.GnnCore._follow_scores`` with ``pick.follow``:
what the network is trained on), and only the detections near that output are scored;
a lost target keeps its last output and the search radius widens. Per target the
best-scoring detection is the pick. With the detector's features a target is
represented by its anchor, the reference detection nearest in position and rotation
(whose seed feature it takes), so the output is the pick moved by the target's offset
from its anchor (``anchor_offset``). Below ``lost_threshold`` the target is lost
(absent, memory untouched) until a detection scores high enough again. With
``refine`` the pick is handed to the tracker's refinement (``refiners.py``).

With ``place=hybrid`` (``match_to=follow``; not in the paper) each target is placed where the hybrid
pipeline's steps put it (``hybrid.py``: the follow matches of its context vote for its motion, then
ICP of its reference neighbourhood), the pick is restricted to the detections within matching cost
1 (dt / 3 cm + dR / 30 deg) of that estimate, and the next frame starts from the estimate instead of
the output: the last output alone, once wrong, rarely leads back (research/studies/public-detections.md,
section 7). With ``place_reacquire`` a target whose estimate's colour fit is low is re-aligned from its
best-scoring detections and placed at the best colour fit: unlike the shape's fit, the colour fit is lower for a
lost estimate than for the truth pose in most frames (section 11). With ``refine_guard`` a refined output whose
placed neighbourhood fits the cloud's colours worse than the unrefined pick's is put back to the pick.
"""

from __future__ import annotations

import numpy as np

from tracking_zoo.errors import ConfigError
from tracking_zoo.frames import Frame
from tracking_zoo.geometry import flip_grasp_rotation, make_pose, pairwise_grasp_cost
from tracking_zoo.grasps import GraspGroup

from .core import FrameView, GnnCore
from .settings import TrackerConfig

FIT_CHECK = 0.005  # m; place_min_fit counts the aligned neighbourhood's points this near the cloud


class PickRuntime(GnnCore):
    """Best-matching detection per target, then refinement."""

    def __init__(self, cfg: TrackerConfig) -> None:
        if cfg.pick.place == "hybrid" and cfg.pick.match_to != "follow":
            raise ConfigError("tracker.pick.place=hybrid needs tracker.pick.match_to=follow")
        if cfg.pick.refine_guard and cfg.pick.place != "hybrid":
            raise ConfigError("tracker.pick.refine_guard needs tracker.pick.place=hybrid")
        super().__init__(cfg, cfg.pick.follow)
        self.opt = cfg.pick
        threshold = cfg.pick.lost_threshold
        if threshold is None and cfg.checkpoint:
            threshold = float(self.manifest.get("lost_threshold", float("-inf")))
        self.threshold = float("-inf") if threshold is None else float(threshold)

    def start(self, frame: Frame) -> None:
        K = len(self.targets)
        self.prev_feats = [None] * K  # (D,) features of each target's last pick (match_to=previous)
        self.prev_context = None  # (1, C, D) the previous frame's detections
        # each target's pose in its anchor's frame: a pick stands for the anchor (core.GnnCore.reset)
        self.offset = np.linalg.inv(self.anchor_poses) @ self.targets.poses
        self.local: list = []  # match_to=follow: the follow step's entries of this frame (core.GnnCore._follow_scores)
        if self.opt.place == "hybrid":
            self.reference_aligner(frame)  # the neighbourhoods of the reference frame

    def step(self, det: GraspGroup, view: FrameView) -> GraspGroup:
        K = len(self.targets)
        self.local = [None] * K
        if self.opt.match_to == "follow":  # the features of the detections some target looks at only
            fd, S = None, self._follow(view, det)
        else:
            fd = self.features_of(view, det, view.ds)
            S = self._scores(fd, det, view.T_cam)
        if self.opt.max_jump > 0:  # optional gate around each target's position in the frame before
            for k in np.nonzero(self.lost_for == 0)[0]:
                far = np.linalg.norm(det.translations - self.estimate[k][:3, 3], axis=1) > self.opt.max_jump
                S[k, far] = -np.inf
        idx = S.argmax(-1)
        best = S[np.arange(K), idx]
        placed = self._hybrid_estimates(view, det) if self.opt.place == "hybrid" else {}
        for k, (P, fit) in placed.items():
            near = pairwise_grasp_cost(P[None, :3, 3], P[None, :3, :3], det.translations, det.rotation_matrices)[0] <= 1.0
            near &= np.isfinite(S[k])
            if fit is not None and fit < self.opt.place_min_fit:
                best[k] = -np.inf  # the estimate fits the cloud poorly: no output this frame
            elif near.any():
                idx[k] = int(np.argmax(np.where(near, S[k], -np.inf)))
                best[k] = S[k, idx[k]]
        self.last_scores = best
        found = np.nonzero((best >= self.threshold) & np.isfinite(best))[0]
        if len(found) == 0:
            self._advance(found, None, None)
            for k, (P, _) in placed.items():
                self.estimate[k], self.lost_for[k] = P, 0
            return GraspGroup.empty()
        picked = det[idx[found]]
        moved = picked.poses @ self.offset[found]
        R, t = moved[:, :3, :3], moved[:, :3, 3]

        def current():  # the picks' features (computed here when the follow step left them out) and seeds
            seeds = self._seeds_at(view.ds, idx[found])
            return (fd[0, idx[found]] if fd is not None else self.features_of(view, picked, seeds)[0]), seeds

        R0, t0 = R, t
        R, t = self.refinement.refine(self, view, found, R, t, current)
        if self.opt.refine_guard and self.cfg.refine:
            R, t = self._guard_refinement(view, found, R0, t0, R, t)
        self._advance(found, R, t)
        for k, (P, _) in placed.items():  # place=hybrid: the next frame starts from the estimate
            self.estimate[k], self.lost_for[k] = P, 0
        if self.opt.match_to == "previous":
            self.prev_feats = [None] * K
            for k in found:
                self.prev_feats[k] = fd[0, idx[k]]
            self.prev_context = fd[:, : self.cfg.inputs.context_grasps]
        return self._output(found, R, t, base=picked)

    def _scores(self, fd, det: GraspGroup, T_cam) -> np.ndarray:
        """Correspondence scores (K, M) of the targets against the detections' features fd (1, M, D) of det
        (T_cam: the move of the frame into the reference camera's frame, None when it is)."""
        return self.net.match(self._query(), fd)[0, : len(self.targets)].cpu().numpy()

    def _guard_refinement(self, view: FrameView, found: np.ndarray, R0: np.ndarray, t0: np.ndarray, R: np.ndarray,
                          t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """refine_guard: the refined R (F, 3, 3), t (F, 3) of targets ``found`` (F,), each put back to the unrefined
        R0, t0 where its reference neighbourhood placed by the refined pose has the lower colour fit."""
        inv = np.linalg.inv(self.ref_poses[found])
        T = np.concatenate([make_pose(R0, t0) @ inv, make_pose(R, t) @ inv])
        fit = self.reference_aligner(view.frame).check(view.points, np.concatenate([found, found]), T, FIT_CHECK,
                                                       colors=view.frame.colors, colour_tol=self.opt.place_colour_tol)
        worse = fit[len(found):] < fit[: len(found)]
        R, t = np.array(R, copy=True), np.array(t, copy=True)
        R[worse], t[worse] = R0[worse], t0[worse]
        return R, t

    def _hybrid_estimates(self, view: FrameView, det: GraspGroup) -> dict:
        """place=hybrid: {target: (its estimate (4, 4), the share of its aligned neighbourhood within FIT_CHECK
        of the cloud, None where ICP did not take)} for the targets the hybrid pipeline's steps find: the
        motion the follow step's matches vote for (``hybrid.votes``), then ICP of the reference
        neighbourhood from it (kept at ``hybrid.align.min_fitness``, else the voted pose stands) or, for a
        target without votes, from its last estimate (found at ``hybrid.align.rescue``)."""
        v = self.cfg.hybrid.votes
        voted = {k: T @ self.estimate[k] for k, (T, n) in self._voted_motions(det, self.local).items()
                 if n >= v.min_inliers}
        out = {k: (P, None) for k, P in voted.items()}
        if self.cfg.hybrid.align.dist <= 0:
            return out
        aligner = self.reference_aligner(view.frame)
        ks, a, taken = self._align_from(aligner, view.points, voted)
        if taken:
            fit = aligner.check(view.points, ks, a.T, FIT_CHECK)
            for k, j in taken.items():
                out[k] = (a.T[j] @ self.ref_poses[k], float(fit[j]))
        if self.opt.place_reacquire > 0:
            out = self._reacquire_placed(view, det, aligner, out)
        return out

    def _reacquire_placed(self, view: FrameView, det: GraspGroup, aligner, out: dict) -> dict:
        """place_reacquire: ``out`` ({target: (estimate (4, 4), fit)}) with each target whose estimate's colour
        fit is below place_reacquire_fit (or that has none) moved to the best colour fit of ICP from its
        ``place_reacquire`` best-scoring follow detections (both gripper flips), where that reaches
        place_reacquire_fit and beats the estimate's. The colour fit, unlike the shape's, is lower for a lost
        estimate than for the truth pose in most frames (research/studies/public-detections.md, section 11)."""
        o, pts, colors = self.opt, view.points, view.frame.colors

        def colour_fit(ks: np.ndarray, T: np.ndarray) -> np.ndarray:
            return aligner.check(pts, ks, T, FIT_CHECK, colors=colors, colour_tol=o.place_colour_tol)

        have = np.array([k for k in out if out[k][1] is not None], dtype=int)
        own = dict(zip(have.tolist(), colour_fit(have, np.stack([out[k][0] for k in have]) @ np.linalg.inv(
            self.ref_poses[have])))) if len(have) else {}
        ks, inits = [], []
        for k, entry in enumerate(self.local):
            if entry is None or own.get(k, -1.0) >= o.place_reacquire_fit:
                continue
            _, cols, _, s = entry
            G = det[cols[np.argsort(-s, kind="stable")[: o.place_reacquire]]].poses
            starts = np.concatenate([G, make_pose(flip_grasp_rotation(G[:, :3, :3]), G[:, :3, 3])])
            ks.extend([k] * len(starts))
            inits.append(starts @ np.linalg.inv(self.ref_poses[k]))
        if not ks:
            return out
        ks_a = np.asarray(ks, dtype=int)
        a = aligner.align(pts, ks_a, np.concatenate(inits))
        fit = colour_fit(ks_a, a.T)
        best = []
        for k in np.unique(ks_a):
            j = np.nonzero(ks_a == k)[0]
            b = j[int(np.argmax(fit[j]))]
            if fit[b] >= o.place_reacquire_fit and fit[b] > own.get(int(k), -1.0):
                best.append(b)
        if best:  # the moved targets' shape fits, in one check
            b = np.asarray(best)
            for k, T, shape in zip(ks_a[b], a.T[b], aligner.check(pts, ks_a[b], a.T[b], FIT_CHECK)):
                out[int(k)] = (T @ self.ref_poses[k], float(shape))
        return out

    def _follow(self, view: FrameView, det: GraspGroup) -> np.ndarray:
        """match_to=follow: scores (K, M) of each target's row placed at its last output (or estimate) against
        the detections near it (-inf elsewhere); only their features are computed (``view``: the frame)."""
        S = np.full((len(self.targets), len(det)), -np.inf)
        local = self.local = self._follow_scores(det, view)
        for k, entry in enumerate(local):
            if entry is not None:
                S[k, entry[1]] = entry[3]
        return S

    def _query(self):
        """The side the detections are matched against: (1, K + C, D).

        match_to=reference: the targets' reference features + the reference frame's context, fixed
        for the sequence. match_to=previous: each target tracked in the previous frame is represented
        by its pick there (a lost one by its reference features, for re-acquisition), the context is
        the previous frame's detections.
        """
        import torch

        if self.opt.match_to != "previous" or self.prev_context is None:
            return self.ref
        K = len(self.targets)
        rows = [self.ref[0, k] if f is None else f for k, f in enumerate(self.prev_feats)]
        return torch.cat([torch.stack(rows)[None], self.prev_context], 1)[:, : K + self.prev_context.shape[1]]


__all__ = ["PickRuntime"]
