"""The part of the gnn runtime both pipelines share: the network, the reference side, the features, the follow step.

At ``reset`` the reference side is computed once: the targets' grasp features and
those of the reference frame's detections (the context), their parts without the
pose code (the hybrid pipeline re-adds it where it places them) and their poses.
With the detector's features a target takes the seed feature of its anchor, the
nearest reference detection (position and rotation), so the pick pipeline reads its pick as the anchor's
counterpart (``anchor_poses``; the targets themselves otherwise).
Every ``update`` drops detections approaching from below, brings the frame into
the reference camera's frame (``inputs.camera_compensation``), encodes it and hands the
rest to the pipeline's ``step`` (``pick.py``, ``hybrid.py``); the answer goes
back to the frame's camera. The refinement both pipelines hand their poses to is one
strategy object built with the tracker (``refiners.py``: none, the memory or the
geometric refiner). Ground truth is never read.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import asdict, dataclass
from functools import cached_property
from typing import Any, Optional

import numpy as np

from tracking_zoo.devices import resolve_device
from tracking_zoo.errors import ConfigError, InputError
from tracking_zoo.frames import Frame
from tracking_zoo.geometry import make_pose, pairwise_grasp_cost, transform_points
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.interfaces import Detections
from tracking_zoo.paths import resolve_path

from .refiners import build_refinement, orthonormal
from .settings import FollowConfig, TrackerConfig


@dataclass
class FrameView:
    """One frame as a pipeline's ``step`` and the refinement see it: the frame, its encoder code
    ``scene`` and crop cloud ``crop``, the detector's features ``ds`` / ``dg`` of the kept detections
    (or None) and T_cam (4, 4), the move of its points into the reference camera's frame (None: they are)."""

    frame: Frame
    scene: Any
    crop: Any
    ds: Any
    dg: Any
    T_cam: Optional[np.ndarray]

    @cached_property
    def points(self) -> np.ndarray:
        """The frame's points (N, 3) float64 in the reference camera's frame (computed once)."""
        return transform_points(np.eye(4) if self.T_cam is None else self.T_cam, self.frame.points)


class GnnCore(ABC):
    """The network, the reference side and the memory of one tracked sequence.

    Subclasses implement ``step`` (one frame, in the reference camera's frame) and may extend
    ``start`` (what the pipeline keeps from the reference frame); ``follow`` is the pipeline's
    options of ``_follow_scores``. ``refinement`` is the strategy both pipelines hand their poses to.
    """

    def __init__(self, cfg: TrackerConfig, follow: FollowConfig) -> None:
        import torch

        from .checkpoint import load_checkpoint
        from .model import GnnNet

        self.cfg, self.follow = cfg, follow
        if cfg.inputs.features == "detector" and not cfg.model.detector_feature_dim:
            raise ConfigError("tracker.inputs.features=detector needs tracker.model.detector_feature_dim > 0 "
                              "(and a checkpoint trained with the detector's features)")
        if cfg.num_threads:
            from tracking_zoo.threads import set_open3d_threads

            torch.set_num_threads(cfg.num_threads)
            set_open3d_threads(cfg.num_threads)  # ICP is bit-reproducible on one thread only
        self.device = resolve_device(cfg.device, "tracker.device")
        self.net = GnnNet(cfg.model)
        self.manifest: dict = {}
        if cfg.checkpoint:
            payload, self.manifest = load_checkpoint(resolve_path(cfg.checkpoint), asdict(cfg.model))
            self.net.load_state_dict(payload["state_dict"])
        self.net.to(self.device).eval()
        self.refinement = build_refinement(cfg, self.device)
        self.ref = None
        self._aligner = None  # reference_aligner: the targets' reference neighbourhoods of the sequence
        self._started = False
        self.L = cfg.model.window
        self.last_scores = np.zeros(0)  # (K,) each target's score in the last update (0 / -inf when not found)

    # -- interface ---------------------------------------------------------------------------
    def reset(self, frame: Frame, detections: Detections, targets: GraspGroup) -> None:
        """Compute the reference side once: the targets' features + the context detections' features."""
        import torch

        self._started = True
        self.cam0 = np.asarray(frame.camera_pose, dtype=np.float64)
        self.targets = targets
        self.ids = targets.track_ids.copy()
        self.last_scores = np.zeros(len(targets))
        self.estimate = list(targets.poses)  # (4, 4) each target's last output (kept while lost)
        self.lost_for = np.zeros(len(targets), dtype=int)  # frames since each target was last found
        if len(targets) == 0:
            self.ref = None
            return
        with torch.inference_mode():
            enc, crop = self._clouds(frame)
            scene = self._encode(enc)
            det = detections.grasps
            keep = self._kept(frame, det)[: self.cfg.inputs.context_grasps]
            ds, dg = self._det_inputs(detections, keep)
            t_seeds = None
            self.anchor_poses = targets.poses  # (K, 4, 4) what each target's features stand for
            if ds is not None:  # targets take the seed feature of the nearest detection, their anchor
                if len(keep) == 0:
                    raise InputError("tracker.inputs.features=detector needs detections in the reference frame")
                near = anchor_indices(targets, det[keep])
                t_seeds = ds[:, torch.as_tensor(near, device=self.device)]
                if self.cfg.pick.anchor_offset:
                    self.anchor_poses = det[keep].poses[near]
            poses = np.concatenate([targets.poses, det[keep].poses]) if len(keep) else targets.poses
            seeds = None if ds is None else torch.cat([t_seeds, ds], 1)
            R, t = self._tensor(poses[:, :3, :3]), self._tensor(poses[:, :3, 3])
            # parts without the pose code, fixed for the sequence (the hybrid pipeline re-adds the pose code)
            self.ref_parts = self.net.features.parts(scene, crop[..., :3], crop[..., 3:], R, t, self.cfg.global_features,
                                                     seeds, dg)
            self.ref_poses = poses  # (K + C, 4, 4) in the reference camera's frame
            self.ref = self.net.features.finish(self.ref_parts, R, t, self.cfg.inputs.pose_code)  # (1, K + C, D)
            self.ref_targets = self.ref[0, : len(targets)]
            self._aligner = None
            self.refinement.start(self, frame)
            self.start(frame)

    def update(self, frame: Frame, detections: Detections) -> GraspGroup:
        """One grasp per target that is found, with its track id, in this frame's camera."""
        import torch

        if not self._started:
            raise InputError("gnn tracker: update() called before reset()")
        if self.ref is None:
            return GraspGroup.empty()
        det = detections.grasps
        keep = self._kept(frame, det)
        if len(keep) == 0:
            return GraspGroup.empty()
        det = det[keep]
        T = self._to_reference_camera(frame)
        if T is not None:
            det = det.transform(T)
        with torch.inference_mode():
            enc, crop = self._clouds(frame, T)
            scene = self._encode(enc)
            ds, dg = self._det_inputs(detections, keep)
            out = self.step(det, FrameView(frame, scene, crop, ds, dg, T))
        return out if T is None else out.transform(np.linalg.inv(T))

    def start(self, frame: Frame) -> None:
        """What the pipeline keeps from the reference frame (called at the end of ``reset``)."""

    @abstractmethod
    def step(self, det: GraspGroup, view: FrameView) -> GraspGroup:
        """One frame: det (M,) the kept detections in the reference camera's frame, ``view`` the frame
        with its encoder code, crop cloud and the detector's features of det."""

    # -- helpers -----------------------------------------------------------------------------
    def reference_aligner(self, frame: Frame):
        """The targets' reference neighbourhoods (``align.ReferenceAligner`` of the reference ``frame``,
        built at the first call after ``reset`` and shared by the hybrid's ICP and the geometric refiner)."""
        if self._aligner is None:
            from .align import ReferenceAligner

            i, a = self.cfg.inputs, self.cfg.hybrid.align
            self._aligner = ReferenceAligner(frame.points, self.targets.translations, i.neighbourhood_radius,
                                             i.neighbourhood_voxel, max(a.dist, 1e-3), point_to_point=a.point_to_point,
                                             point_to_plane=a.point_to_plane,
                                             colors=frame.colors)
        return self._aligner

    def _kept(self, frame: Frame, det: GraspGroup) -> np.ndarray:
        """Indices of the detections kept: those not approaching from below (world z up), when asked."""
        if not self.cfg.inputs.drop_from_below:
            return np.arange(len(det))
        approach_world = np.einsum("ij,nj->ni", frame.camera_pose[:3, :3], det.rotation_matrices[:, :, 0])
        return np.nonzero(~(approach_world[:, 2] > 0.0))[0]

    def _encode(self, enc):
        """The encoder's scene code of an encoder cloud (1, N, 6); None when the detector gives the features."""
        return None if self.cfg.inputs.features == "detector" else self.net.features.encode(enc[..., :3], enc[..., 3:])

    def _clouds(self, frame: Frame, T: np.ndarray | None = None):
        """Encoder and crop clouds (1, N, 6) [xyz, rgb], optionally moved by T (4, 4)."""
        import torch

        rng = np.random.default_rng(1000 + frame.index)  # deterministic subsampling per frame
        m = self.cfg.model
        pts = frame.points if T is None else transform_points(T, frame.points).astype(np.float32)
        out = []
        for n in (m.encoder_points, m.crop_points):
            idx = rng.choice(len(pts), n, replace=len(pts) < n)
            out.append(torch.as_tensor(np.concatenate([pts[idx], frame.colors[idx]], 1), device=self.device)[None])
        return out

    def _to_reference_camera(self, frame: Frame) -> np.ndarray | None:
        """T (4, 4) from this frame's camera to the reference frame's camera (None when identical or off).

        Frame.camera_pose is an observation (the robot knows where its camera is); working in the
        reference camera's frame makes a moving camera look like the fixed one the network was trained with.
        """
        if not self.cfg.inputs.camera_compensation:
            return None
        T = np.linalg.inv(self.cam0) @ frame.camera_pose
        return None if np.allclose(T, np.eye(4), atol=1e-9) else T

    def _tensor(self, a: np.ndarray):
        import torch

        return torch.as_tensor(np.asarray(a, dtype=np.float32), device=self.device)[None]

    def _feats(self, scene, crop, grasps: GraspGroup, det_seeds=None, det_glob=None):
        """Features (1, M, D) of any grasps in this frame."""
        R, t = self._tensor(grasps.rotation_matrices), self._tensor(grasps.translations)
        return self.net.features(scene, crop[..., :3], crop[..., 3:], R, t, self.cfg.global_features, det_seeds, det_glob,
                                 self.cfg.inputs.pose_code)

    def features_of(self, view: FrameView, grasps: GraspGroup, det_seeds=None):
        """Features (1, M, D) of any grasps in the frame of ``view`` (det_seeds (1, M, Cd): their detector seeds)."""
        return self._feats(view.scene, view.crop, grasps, det_seeds, view.dg)

    def _det_inputs(self, detections: Detections, keep: np.ndarray):
        """The detector's feature tensors of the kept detections ((1, M, Cd), (1, Cd)) with features=detector."""
        if self.cfg.inputs.features != "detector":
            return None, None
        if detections.seed_features is None or detections.global_feature is None:
            raise InputError("tracker.inputs.features=detector: the detector gives no seed_features / global_feature "
                             "(graspnet and contact_graspnet do)")
        if self.cfg.model.detector_feature_dim != detections.seed_features.shape[1]:
            raise ConfigError(
                f"tracker.inputs.features=detector: the detector gives {detections.seed_features.shape[1]}-d features but "
                f"tracker.model.detector_feature_dim is {self.cfg.model.detector_feature_dim}"
            )
        return self._tensor(detections.seed_features[keep]), self._tensor(detections.global_feature)

    def _seeds_at(self, ds, idx: np.ndarray):
        """The detector seed features (1, F, Cd) of detections idx (F,), or None without them."""
        import torch

        return None if ds is None else ds[:, torch.as_tensor(idx, device=self.device)]

    def _advance(self, found, R: np.ndarray | None, t: np.ndarray | None) -> None:
        """End of a frame: targets ``found`` now sit at R (F, 3, 3), t (F, 3); the others were not found once more."""
        self.lost_for += 1
        for j, k in enumerate(found):
            self.estimate[k] = poses(R[j : j + 1], t[j : j + 1])[0]
            self.lost_for[k] = 0

    def _follow_scores(self, det: GraspGroup, view: FrameView) -> list:
        """Follow: each target's reference side (itself + the reference context within ``follow.context``)
        matched with its pose code placed at the target's ``estimate`` (``lost_for`` widens
        ``follow.radius``; ``follow`` the pipeline's FollowConfig) against the detections near it. Per target (context poses (R, 4, 4) placed at its estimate, detection indices (Mk,),
        the context's scores against them (R, Mk), the target's own scores (Mk,)), None where no
        detection is near. The features of det (in the frame of ``view``) are computed only for
        those some target looks at."""
        import torch

        from .attention import Packed

        K, M, fc = len(self.targets), len(det), self.follow
        local: list = [None] * K
        P = self.ref_poses
        ctx = np.arange(K, len(P))
        batch = []  # (target, reference rows, detection columns, placed reference poses)
        for k in range(K):
            T = self.estimate[k] @ np.linalg.inv(P[k])
            rows = ctx
            if fc.context > 0:
                rows = ctx[np.linalg.norm(P[ctx, :3, 3] - P[k, :3, 3], axis=1) <= fc.context]
            rows = np.concatenate([[k], rows])
            dist = np.linalg.norm(det.translations - self.estimate[k][:3, 3], axis=1)
            cols = np.arange(M)
            if fc.radius > 0:
                cols = np.nonzero(dist <= fc.radius * (1 + self.lost_for[k]))[0]
            if 0 < fc.detections < len(cols):
                cols = cols[np.argsort(dist[cols], kind="stable")[: fc.detections]]
            if len(cols):
                batch.append((k, rows, cols, T[None] @ P[rows]))
        if not batch:
            return local
        D = self.ref.shape[-1]
        fd = torch.zeros((1, M, D), device=self.device)
        used = np.unique(np.concatenate([b[2] for b in batch]))
        fd[:, torch.as_tensor(used, device=self.device)] = self.features_of(view, det[used], self._seeds_at(view.ds, used))
        # one padded GNN call for all targets (masks keep the padding out of the attention)
        nr, nc = max(len(b[1]) for b in batch), max(len(b[2]) for b in batch)
        rows_i, cols_i = np.zeros((len(batch), nr), int), np.zeros((len(batch), nc), int)
        va, vb = np.zeros((len(batch), nr), bool), np.zeros((len(batch), nc), bool)
        placed = np.tile(np.eye(4), (len(batch), nr, 1, 1))
        for b, (k, rows, cols, moved) in enumerate(batch):
            rows_i[b, : len(rows)], va[b, : len(rows)], placed[b, : len(rows)] = rows, True, moved
            cols_i[b, : len(cols)], vb[b, : len(cols)] = cols, True
        dev = self.device
        x = self.ref_parts[0, torch.as_tensor(rows_i[va], device=dev)]  # (R, 4C) the real rows only
        q = self.net.features.finish(x, torch.as_tensor(placed[va][:, :3, :3], dtype=torch.float32, device=dev),
                                     torch.as_tensor(placed[va][:, :3, 3], dtype=torch.float32, device=dev), self.cfg.inputs.pose_code)
        va_t = torch.as_tensor(va, device=dev)
        Sb = self.net.match(Packed(q, va_t).padded(q), fd[0, torch.as_tensor(cols_i, device=dev)], va_t,
                            torch.as_tensor(vb, device=dev)).cpu().numpy()
        for b, (k, rows, cols, moved) in enumerate(batch):
            local[k] = (moved[1:], cols, Sb[b, 1 : len(rows), : len(cols)], Sb[b, 0, : len(cols)])
        return local

    def _voted_motions(self, det: GraspGroup, local: list) -> dict[int, tuple[np.ndarray, int]]:
        """{target: (motion (4, 4) since its last estimate, agreeing votes)} from the (mutual) best
        matches of its context grasps (``local``: ``_follow_scores``' entries; ``hybrid.votes``), for the
        targets whose matches give a motion at all."""
        from .transfer import estimate_motion, mutual_matches

        votes, out = self.cfg.hybrid.votes, {}
        for k, entry in enumerate(local):
            if entry is None:
                continue
            placed, cols, Sk, _ = entry
            rows, mcols = mutual_matches(Sk) if votes.mutual else (np.arange(len(Sk)), Sk.argmax(1))
            m = estimate_motion(placed[rows, :3, 3], det[cols[mcols]].translations, votes.inlier)
            if m is not None:
                out[k] = (m.T, m.inliers)
        return out

    def _align_from(self, aligner, pts: np.ndarray, start: dict[int, np.ndarray]):
        """ICP of the reference neighbourhoods onto pts (N, 3) (``hybrid.align``): of the targets in
        ``start`` from those poses (4, 4) and, with ``align.rescue``, of every other target from its last
        estimate. Returns (the targets aligned (F,), the ``align.Alignment``, {target: its row} for the
        fits that take: ``align.min_fitness`` from a start, ``align.rescue`` from the estimate); a
        taken target's pose is ``alignment.T[row] @ ref_poses[target]``. (None, None, {}) when none."""
        a_opt = self.cfg.hybrid.align
        rescue = [k for k in range(len(self.targets)) if k not in start] if a_opt.rescue > 0 else []
        ks = np.asarray(list(start) + rescue, dtype=int)
        if not len(ks):
            return None, None, {}
        init = np.stack([start.get(k, self.estimate[k]) for k in ks]) @ np.linalg.inv(self.ref_poses[ks])
        a = aligner.align(pts, ks, init)
        taken = {int(k): j for j, k in enumerate(ks) if a.fitness[j] >= (a_opt.min_fitness if k in start else a_opt.rescue)}
        return ks, a, taken

    def _output(self, found: np.ndarray, R: np.ndarray, t: np.ndarray, base: GraspGroup | None = None) -> GraspGroup:
        """The output grasps of targets ``found`` (F,) at R (F, 3, 3), t (F, 3), scored by ``last_scores``;
        the other columns (width, depth...) from ``base`` (F,) or the targets."""
        src = self.targets[found] if base is None else base
        return src.with_poses(poses(R, t)).with_columns(scores=self.last_scores[found], object_ids=-1,
                                                        track_ids=self.ids[found])


def anchor_indices(targets: GraspGroup, detections: GraspGroup) -> np.ndarray:
    """Each target's anchor (K,): the index of the detection nearest to it in the grasp cost
    (dt / 3 cm + dR / 30 deg, rotation included). A detector gives many grasps about one contact
    point, and the one nearest in position alone is often turned by 60-110 deg from the target."""
    return pairwise_grasp_cost(targets.translations, targets.rotation_matrices, detections.translations,
                               detections.rotation_matrices).argmin(1)


def poses(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Poses (F, 4, 4) from rotations R (F, 3, 3), orthonormalised, and translations t (F, 3)."""
    return make_pose(np.stack([orthonormal(r) for r in R]), t)


__all__ = ["FrameView", "GnnCore", "anchor_indices", "orthonormal", "poses"]
