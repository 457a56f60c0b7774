"""The default pipeline (``tracker.pipeline=hybrid``; not in the paper): correspondence votes, then ICP.

Per target k and frame:

1. follow (``hybrid.follow``): the target's reference side (itself + the reference context
   within ``context``) keeps its reference parts but gets the pose code of those
   grasps moved onto the target's last estimate (T_k = E_k G_k^-1), so the network
   sees one frame's displacement, not the sequence's; only the ``detections``
   detections nearest the estimate (within ``radius``, widening while lost)
   are scored, all targets in one padded, masked GNN call;
2. votes (``hybrid.votes``): the context grasps' (mutual) best matches vote for a rigid motion
   (``transfer.py``); with at least ``min_inliers`` agreeing votes the estimate moves by it;
3. align (``hybrid.align``, ``dist`` > 0): ICP of the target's reference neighbourhood onto the
   cloud (``align.py``) from the voted motion; a target without enough votes is
   aligned from its last estimate and found at a fitness of ``rescue``;
4. re-acquisition (``hybrid.reacquire``, ``detections`` > 0): a target still not found is aligned
   from each of its ``detections`` best-scoring detections (the target's own row of the scores, those
   scoring at least ``min_score``; both gripper flips: the motion that brings its reference grasp
   onto the detection) and found at the best fit when ``fitness`` of its points lie
   within ``check`` of the cloud;
5. refinement (``refine``, ``refiner``) of the result.

The output is the (refined) estimate, scored by its vote count (the ICP fitness for
a rescued or re-acquired target); a target not found keeps its estimate and is absent.
"""

from __future__ import annotations

import numpy as np

from tracking_zoo.frames import Frame
from tracking_zoo.geometry import flip_grasp_rotation, make_pose
from tracking_zoo.grasps import GraspGroup

from .core import FrameView, GnnCore
from .settings import TrackerConfig


class HybridRuntime(GnnCore):
    """Follow + correspondence-voted motion + ICP alignment, then refinement."""

    def __init__(self, cfg: TrackerConfig) -> None:
        super().__init__(cfg, cfg.hybrid.follow)
        self.opt = cfg.hybrid

    def start(self, frame: Frame) -> None:
        self.aligner = self.reference_aligner(frame) if self.opt.align.dist > 0 else None

    def step(self, det: GraspGroup, view: FrameView) -> GraspGroup:
        ds = view.ds
        local = self._follow_scores(det, view)
        self.last_scores = np.zeros(len(self.targets))
        found, moved = [], []
        for k, (T, inliers) in self._voted_motions(det, local).items():
            if inliers < self.opt.votes.min_inliers:
                continue
            found.append(k)
            moved.append(T @ self.estimate[k])
            self.last_scores[k] = inliers
        if self.aligner is not None:
            found, moved = self._align(view.points, found, moved)
            if self.opt.reacquire.detections > 0:
                found, moved = self._reacquire(view.points, det, local, found, moved)
        if not found:
            self._advance(found, None, None)
            return GraspGroup.empty()
        found_a = np.asarray(found)
        R, t = np.stack(moved)[:, :3, :3], np.stack(moved)[:, :3, 3]

        def current():  # the found poses' features, each with the seed feature of its nearest detection
            seeds = self._seeds_at(ds, np.linalg.norm(t[:, None] - det.translations[None], axis=-1).argmin(1))
            return self.features_of(view, GraspGroup.from_parts(R, t), seeds)[0], seeds

        R, t = self.refinement.refine(self, view, found_a, R, t, current)
        self._advance(found, R, t)
        shown = self.last_scores[found_a] >= self.opt.votes.output_inliers
        if not shown.any():
            return GraspGroup.empty()
        return self._output(found_a[shown], R[shown], t[shown])

    def _align(self, pts: np.ndarray, found: list, moved: list) -> tuple[list, list]:
        """The poses (4, 4) of targets ``found`` refined by ICP of their reference neighbourhoods onto
        pts (N, 3) (the voted pose stays where the fit is poor); with ``align.rescue``, targets without
        enough votes are aligned from their last estimate and found when the fit reaches it. Returns the
        found targets and their poses, in target order."""
        start = dict(zip(found, moved))
        _, a, taken = self._align_from(self.aligner, pts, start)
        out = {}
        for k, j in taken.items():
            out[k] = a.T[j] @ self.ref_poses[k]
            self.last_scores[k] = max(self.last_scores[k], float(a.fitness[j]))
        for k in start:
            out.setdefault(k, start[k])
        return _in_target_order(out)

    def _reacquire(self, pts: np.ndarray, det: GraspGroup, local: list, found: list, moved: list) -> tuple[list, list]:
        """Targets not ``found`` with detections near: ICP of their reference neighbourhoods onto pts
        (N, 3) from the motions that bring the reference grasp onto one of its ``reacquire.detections``
        best-scoring detections (of those scoring at least ``reacquire.min_score``), either gripper
        flip; found at the best fit when ``reacquire.fitness`` of the aligned points lie within
        ``reacquire.check`` of the cloud. Returns the found targets and their poses (4, 4), in target order."""
        have, opt = set(found), self.opt.reacquire
        ks, inits = [], []
        for k, entry in enumerate(local):
            if k in have or entry is None:
                continue
            _, cols, _, s = entry
            top = np.argsort(-s, kind="stable")[: opt.detections]
            if opt.min_score is not None:
                top = top[s[top] >= opt.min_score]
            if not len(top):
                continue
            G = det[cols[top]].poses  # (n, 4, 4)
            flipped = make_pose(flip_grasp_rotation(G[:, :3, :3]), G[:, :3, 3])
            starts = np.stack([G, flipped], 1).reshape(-1, 4, 4) @ np.linalg.inv(self.ref_poses[k])
            ks.extend([k] * len(starts))
            inits.extend(starts)
        if not ks:
            return found, moved
        ks_a = np.asarray(ks, dtype=int)
        a = self.aligner.align(pts, ks_a, np.stack(inits), check_dist=opt.check)
        out = dict(zip(found, moved))
        for k in np.unique(ks_a):
            j = np.nonzero(ks_a == k)[0]
            best = j[int(np.argmax(a.fitness[j]))]
            if a.fitness[best] >= opt.fitness:
                out[int(k)] = a.T[best] @ self.ref_poses[k]
                self.last_scores[k] = float(a.fitness[best])
        return _in_target_order(out)


def _in_target_order(poses: dict[int, np.ndarray]) -> tuple[list, list]:
    """{target: pose (4, 4)} -> (targets, poses), in target order."""
    order = sorted(poses)
    return order, [poses[k] for k in order]


__all__ = ["HybridRuntime"]
