"""Runtime of the gnn tracker: what ``GnnTracker.reset`` / ``update`` do.

Per target k the tracker keeps: its reference feature (computed once at reset,
together with the context features of the reference frame's detections), a
bounded memory pool of (frame index, feature, refined pose) and nothing else,
so memory is constant over arbitrarily long sequences. Every update:

1. drop detections approaching from below (world z up, via ``frame.camera_pose``);
2. encode the frame, compute the detections' features, run the GNN between the
   reference side (targets + context) and the detections, S = <f1, f2> / d;
3. per target, the best-scoring detection; below ``lost_threshold`` the target
   is lost (absent from the output, memory untouched) and is re-acquired as soon
   as a detection scores high enough again (matching is always to the reference);
4. refinement (``refine``): window = reference + L-2 pool entries sampled
   uniformly in time (padded by repetition when the pool is short) + current;
   the refined history poses replace the pool's, the refined current grasp (pose
   and its recomputed features) is appended; a full pool drops every other entry.
With ``follow`` + ``output=transfer`` (configs/tracker/gnn.yaml) steps 3-4 are
instead: each target's estimate moves by the motion its context matches vote for
(``transfer.py``), then, with ``align_dist``, by ICP of its reference neighbourhood
onto the cloud (``align.py``; targets without enough votes are aligned from their
last estimate and found at a fitness of ``align_rescue``); the output is the
(refined) estimate, its score the vote count (the fitness for a rescued target).
Ground truth is never read.
"""

from __future__ import annotations

import numpy as np

from tracking_zoo.errors import ConfigError, InputError
from tracking_zoo.frames import Frame
from tracking_zoo.geometry import transform_points
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.interfaces import Detections

from .settings import TrackerConfig


class _Pool:
    """Bounded memory of one target: lists of frame indices, features (D,), R (3, 3), t (3,) and
    crops (local (S, 3), valid (S,); None without ``model.refine_geometry``)."""

    def __init__(self, size: int) -> None:
        self.size = max(2, size)
        self.frames: list[int] = []
        self.feats: list = []
        self.R: list = []
        self.t: list = []
        self.crops: list = []

    def __len__(self) -> int:
        return len(self.frames)

    def add(self, frame: int, feat, R, t, crop=None) -> None:
        if len(self.frames) >= self.size:  # thin uniformly in time, keep the newest
            keep = list(range(len(self.frames) - 1, -1, -2))[::-1]
            for name in ("frames", "feats", "R", "t", "crops"):
                setattr(self, name, [getattr(self, name)[i] for i in keep])
        self.frames.append(frame)
        self.feats.append(feat)
        self.R.append(R)
        self.t.append(t)
        self.crops.append(crop)

    def sample(self, n: int) -> list[int]:
        """n pool indices spread uniformly over the stored past, oldest first, repeated when short."""
        if not self.frames or n <= 0:
            return []
        return [int(i) for i in np.linspace(0, len(self.frames) - 1, n).round()]


class GnnRuntime:
    """Holds the network, the reference features and the per-target memory."""

    def __init__(self, cfg: TrackerConfig) -> None:
        import torch

        from .checkpoint import load_checkpoint
        from .model import GnnNet
        from .train import resolve

        self.cfg = cfg
        if cfg.match_to not in ("reference", "previous"):
            raise ConfigError(f"tracker.match_to={cfg.match_to!r}: choose 'reference' or 'previous'")
        if cfg.pick not in ("argmax", "nearest"):
            raise ConfigError(f"tracker.pick={cfg.pick!r}: choose 'argmax' or 'nearest'")
        if cfg.output not in ("pick", "transfer"):
            raise ConfigError(f"tracker.output={cfg.output!r}: choose 'pick' or 'transfer'")
        if cfg.transfer_rotation not in ("kabsch", "pairs"):
            raise ConfigError(f"tracker.transfer_rotation={cfg.transfer_rotation!r}: choose 'kabsch' or 'pairs'")
        if cfg.align_dist > 0 and cfg.output != "transfer":
            raise ConfigError("tracker.align_dist > 0 needs tracker.output=transfer")
        if cfg.output == "transfer" and not cfg.follow:
            raise ConfigError("tracker.output=transfer needs tracker.follow=true")
        if cfg.num_threads:
            from tracking_zoo.threads import set_open3d_threads

            torch.set_num_threads(cfg.num_threads)
            set_open3d_threads(cfg.num_threads)  # ICP is bit-reproducible on one thread only
        if cfg.device == "auto":
            self.device = "cuda" if torch.cuda.is_available() else "cpu"
        else:
            if cfg.device.startswith("cuda") and not torch.cuda.is_available():
                raise ConfigError(f"tracker.device={cfg.device!r} but torch sees no CUDA device; use cpu or auto")
            self.device = cfg.device
        self.net = GnnNet(cfg.model)
        self.manifest: dict = {}
        threshold = cfg.lost_threshold
        if cfg.checkpoint:
            from dataclasses import asdict

            payload, self.manifest = load_checkpoint(resolve(cfg.checkpoint), asdict(cfg.model))
            self.net.load_state_dict(payload["state_dict"])
            if threshold is None:
                threshold = float(self.manifest.get("lost_threshold", float("-inf")))
        self.threshold = float("-inf") if threshold is None else float(threshold)
        self.net.to(self.device).eval()
        self.ref = None
        self._started = False
        self.L = cfg.model.window

    # -- helpers -------------------------------------------------------------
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

        Frame.camera_pose is an observation (the robot knows where its camera is);
        working in the reference camera's frame makes a moving camera look like
        the fixed one the network was trained with.
        """
        if not self.cfg.camera_compensation:
            return None
        T = np.linalg.inv(self.cam0) @ frame.camera_pose
        return None if np.allclose(T, np.eye(4), atol=1e-9) else T

    def _tensor(self, a: np.ndarray):
        import torch

        return torch.as_tensor(np.asarray(a, dtype=np.float32), device=self.device)[None]

    def _feats(self, scene, crop, grasps: GraspGroup, det_seeds=None, det_glob=None):
        R, t = self._tensor(grasps.rotation_matrices), self._tensor(grasps.translations)
        return self.net.features(scene, crop[..., :3], crop[..., 3:], R, t, self.cfg.global_features, det_seeds, det_glob,
                                 self.cfg.pose_code)

    def _det_inputs(self, detections: Detections, keep: np.ndarray | None = None):
        """Detector feature tensors when the config asks for them (and they are offered)."""
        if not self.cfg.detector_features:
            return None, None
        if detections.seed_features is None or detections.global_feature is None:
            return None, None
        if self.cfg.model.detector_feature_dim != detections.seed_features.shape[1]:
            raise ConfigError(
                f"tracker.detector_features=true: the detector gives {detections.seed_features.shape[1]}-d features but "
                f"tracker.model.detector_feature_dim is {self.cfg.model.detector_feature_dim}"
            )
        seeds = detections.seed_features if keep is None else detections.seed_features[keep]
        return self._tensor(seeds), self._tensor(detections.global_feature)

    def _crops(self, crop, R: np.ndarray, t: np.ndarray):
        """The refiner's crops of grasps R (F, 3, 3), t (F, 3) in a crop cloud (1, N, 6): local points
        (F, S, 3) and valid (F, S) (``features.cylinder_crop``); None without ``model.refine_geometry``."""
        from .features import cylinder_crop

        if not self.cfg.model.refine_geometry:
            return None
        loc, _, valid = cylinder_crop(crop[..., :3], crop[..., 3:], self._tensor(R), self._tensor(t), **self.net.features.crop)
        return loc[0], valid[0]

    def _from_below(self, frame: Frame, grasps: GraspGroup) -> np.ndarray:
        """(M,) bool: approach axis points up in the world (the grasp comes from below)."""
        approach_world = np.einsum("ij,nj->ni", frame.camera_pose[:3, :3], grasps.rotation_matrices[:, :, 0])
        return approach_world[:, 2] > 0.0

    # -- interface -------------------------------------------------------------
    def reset(self, frame: Frame, detections: Detections, targets: GraspGroup) -> None:
        """Compute the reference side once: target features + context detections' features."""
        import torch

        self._started = True
        self.cam0 = np.asarray(frame.camera_pose, dtype=np.float64)
        with torch.inference_mode():
            self.targets = targets
            self.ids = targets.track_ids.copy()
            self.pools = [_Pool(self.cfg.memory_size) for _ in range(len(targets))]
            # each target's last output (R (3, 3), t (3,)), None while lost; the reference to begin with
            self.last_pose = list(zip(targets.rotation_matrices, targets.translations))
            if len(targets) == 0:
                self.ref = None
                return
            enc, crop = self._clouds(frame)
            scene = self.net.features.encode(enc[..., :3], enc[..., 3:])
            det = detections.grasps
            keep = np.nonzero(~self._from_below(frame, det))[0] if self.cfg.drop_from_below else np.arange(len(det))
            keep = keep[: self.cfg.context_grasps]
            ds, dg = self._det_inputs(detections, keep)
            t_seeds = None
            if ds is not None:  # targets take the seed feature of the nearest detection
                if len(keep) == 0:
                    raise ConfigError("tracker.detector_features=true needs detections in the reference frame")
                near = np.linalg.norm(targets.translations[:, None] - det.translations[keep][None], axis=-1).argmin(1)
                t_seeds = ds[:, torch.as_tensor(near, device=self.device)]
            poses = np.concatenate([targets.poses, det[keep].poses]) if len(keep) else targets.poses
            seeds = None if ds is None else torch.cat([t_seeds, ds], 1)
            R, t = self._tensor(poses[:, :3, :3]), self._tensor(poses[:, :3, 3])
            # parts without the pose code, fixed for the sequence (follow re-adds the pose code each frame)
            self.ref_parts = self.net.features.parts(scene, crop[..., :3], crop[..., 3:], R, t, self.cfg.global_features,
                                                     seeds, dg)
            self.ref_poses = poses  # (K + C, 4, 4) in the reference camera's frame
            self.ref = self.net.features.finish(self.ref_parts, R, t, self.cfg.pose_code)  # (1, K + C, D)
            self.ref_targets = self.ref[0, : len(targets)]
            self.ref_crops = self._crops(crop, targets.rotation_matrices, targets.translations)  # refine_geometry
            self.estimate = list(targets.poses)  # (4, 4) each target's last estimate (kept while lost)
            self.lost_for = np.zeros(len(targets), dtype=int)
            self.motion = [np.eye(4) for _ in range(len(targets))]  # each target's last frame-to-frame motion
            self.prev_feats = [None] * len(targets)  # (D,) features of each target's last pick
            self.prev_context = None  # (1, C, D) the previous frame's detections
            self.aligner = None
            if self.cfg.align_dist > 0:
                from .align import ReferenceAligner

                c = self.cfg
                self.aligner = ReferenceAligner(frame.points, targets.translations, c.align_radius, c.align_voxel,
                                                c.align_dist, point_to_point=c.align_point_to_point)

    def update(self, frame: Frame, detections: Detections) -> GraspGroup:
        """One grasp per target that is not lost, with its track id."""
        import torch

        if not self._started:
            raise InputError("gnn tracker: update() called before reset()")
        if self.ref is None:
            return GraspGroup.empty()
        det = detections.grasps
        keep = np.nonzero(~self._from_below(frame, det))[0] if self.cfg.drop_from_below else np.arange(len(det))
        if len(keep) == 0:
            return GraspGroup.empty()
        det = det[keep]
        T = self._to_reference_camera(frame)
        if T is not None:
            det = det.transform(T)
        with torch.inference_mode():
            enc, crop = self._clouds(frame, T)
            scene = self.net.features.encode(enc[..., :3], enc[..., 3:])
            ds, dg = self._det_inputs(detections, keep)
            K = len(self.targets)
            if self.cfg.follow:
                fd, S, local = self._follow_scores(det, lambda idx: self._feats(
                    scene, crop, det[idx], None if ds is None else ds[:, torch.as_tensor(idx, device=self.device)], dg))
                if self.cfg.output == "transfer":
                    out = self._transfer(frame, scene, crop, local, det, ds, dg, T)
                    return out if T is None else out.transform(np.linalg.inv(T))
            else:
                fd = self._feats(scene, crop, det, ds, dg)
                S = self.net.match(self._query(), fd)[0, :K].cpu().numpy()  # (K, M)
            if self.cfg.max_jump > 0:  # optional gate around each target's last tracked position
                for k in range(K):
                    if self.last_pose[k] is not None:
                        far = np.linalg.norm(det.translations - self.last_pose[k][1], axis=1) > self.cfg.max_jump
                        S[k, far] = -np.inf
            idx = S.argmax(-1)
            best = S[np.arange(K), idx]
            self.last_best = best  # (K,) best score per target (diagnostics, threshold choice on val)
            found = np.nonzero((best >= self.threshold) & np.isfinite(best))[0]
            last_pose, self.last_pose = self.last_pose, [None] * K
            if len(found) == 0:
                self._advance(found, None, None)
                return GraspGroup.empty()
            if self.cfg.pick == "nearest":
                idx[found] = self._nearest_picks(S[found], found, det, idx[found], last_pose)
            picked = det[idx[found]]
            R = picked.rotation_matrices.copy()
            t = picked.translations.copy()
            if self.cfg.refine:
                pick_seeds = None if ds is None else ds[:, torch.as_tensor(idx[found], device=self.device)]
                R, t = self._refine(frame, scene, crop, found, fd[0, idx[found]], R, t, pick_seeds, dg)
            self._advance(found, R, t)
            for j, k in enumerate(found):
                self.last_pose[k] = (R[j], t[j])
            if self.cfg.match_to == "previous":
                self.prev_feats = [None] * K
                for j, k in enumerate(found):
                    self.prev_feats[k] = fd[0, idx[k]]
                self.prev_context = fd[:, : self.cfg.context_grasps]
            out = picked.with_poses(_poses(R, t)).with_columns(scores=best[found], object_ids=-1, track_ids=self.ids[found])
            return out if T is None else out.transform(np.linalg.inv(T))

    def _nearest_picks(self, S: np.ndarray, found: np.ndarray, det: GraspGroup, best: np.ndarray,
                       last_pose: list) -> np.ndarray:
        """Per row of S (F, M): among the detections scoring within ``pick_margin`` of the row's best,
        the one nearest (dt / 3 cm + dR / 30 deg) to the target's last output; the best where the
        target has no last output (lost, or the first frame after the reference: its reference pose)."""
        from tracking_zoo.geometry import pairwise_grasp_cost

        out = best.copy()
        for f, k in enumerate(found):
            if last_pose[k] is None:
                continue
            R, t = last_pose[k]
            cand = np.nonzero(S[f] >= S[f, best[f]] - self.cfg.pick_margin)[0]
            cost = pairwise_grasp_cost(t[None], R[None], det.translations[cand], det.rotation_matrices[cand])[0]
            out[f] = cand[int(np.argmin(cost))]
        return out

    def _advance(self, found, R: np.ndarray | None, t: np.ndarray | None) -> None:
        """End of a frame: targets ``found`` now sit at R (F, 3, 3), t (F, 3), the others were not
        found once more. Updates each estimate, its frame-to-frame motion (identity after a lost
        frame) and the frames-lost counters that follow's windows grow with."""
        self.lost_for += 1
        for j, k in enumerate(found):
            new = _poses(R[j : j + 1], t[j : j + 1])[0]
            self.motion[k] = new @ np.linalg.inv(self.estimate[k]) if self.lost_for[k] == 1 else np.eye(4)
            self.estimate[k] = new
            self.lost_for[k] = 0

    def _follow_scores(self, det: GraspGroup, feats) -> tuple:
        """follow: the detections' features (1, M, D), computed by ``feats(indices)`` only for the
        detections some target looks at (zeros elsewhere: most of them, at large M), scores (K, M) of
        each target against the detections near its last estimate (-inf elsewhere), and per target
        (context poses (R, 4, 4) placed at the estimate, detection indices (Mk,), their scores (R, Mk),
        the context's rows of ``ref_poses`` (R,), the target's own scores (Mk,)) for ``output=transfer``
        (None where no detection is near).

        Target k's reference side (itself + context) keeps its reference parts, but its pose code is
        that of the reference grasps moved by T_k = E_k G_k^-1 (E_k its last estimate, G_k its
        reference pose), so the displacement the network sees is one frame's, not the sequence's.
        """
        import torch

        K, M = len(self.targets), len(det)
        S = np.full((K, M), -np.inf)
        local: list = [None] * K
        P = self.ref_poses
        ctx = np.arange(K, len(P))
        self.predicted = [self.motion[k] @ self.estimate[k] if self.cfg.follow_velocity else self.estimate[k]
                          for k in range(K)]
        batch = []  # (target, reference rows, detection columns, placed reference poses)
        for k in range(K):
            T = self.predicted[k] @ np.linalg.inv(P[k])
            rows = ctx
            if self.cfg.follow_context > 0:
                rows = ctx[np.linalg.norm(P[ctx, :3, 3] - P[k, :3, 3], axis=1) <= self.cfg.follow_context]
            rows = np.concatenate([[k], rows])
            dist = np.linalg.norm(det.translations - self.predicted[k][:3, 3], axis=1)
            cols = np.arange(M)
            if self.cfg.follow_radius > 0:
                cols = np.nonzero(dist <= self.cfg.follow_radius * (1 + self.lost_for[k]))[0]
            if 0 < self.cfg.follow_detections < len(cols):
                cols = cols[np.argsort(dist[cols], kind="stable")[: self.cfg.follow_detections]]
            if len(cols):
                batch.append((k, rows, cols, T[None] @ P[rows]))
        D = self.ref.shape[-1]
        fd = torch.zeros((1, M, D), device=self.device)
        if not batch:
            return fd, S, local
        used = np.unique(np.concatenate([b[2] for b in batch]))
        fd[:, torch.as_tensor(used, device=self.device)] = feats(used)
        # one padded GNN call for all targets (masks keep the padding out of the attention)
        nr, nc = max(len(b[1]) for b in batch), max(len(b[2]) for b in batch)
        rows_i, cols_i = np.zeros((len(batch), nr), int), np.zeros((len(batch), nc), int)
        va, vb = np.zeros((len(batch), nr), bool), np.zeros((len(batch), nc), bool)
        placed = np.tile(np.eye(4), (len(batch), nr, 1, 1))
        for b, (k, rows, cols, moved) in enumerate(batch):
            rows_i[b, : len(rows)], va[b, : len(rows)], placed[b, : len(rows)] = rows, True, moved
            cols_i[b, : len(cols)], vb[b, : len(cols)] = cols, True
        dev = self.device
        x = self.ref_parts[0, torch.as_tensor(rows_i, device=dev)]  # (B, nr, 4C)
        q = self.net.features.finish(x, torch.as_tensor(placed[..., :3, :3], dtype=torch.float32, device=dev),
                                     torch.as_tensor(placed[..., :3, 3], dtype=torch.float32, device=dev), self.cfg.pose_code)
        Sb = self.net.match(q, fd[0, torch.as_tensor(cols_i, device=dev)], torch.as_tensor(va, device=dev),
                            torch.as_tensor(vb, device=dev)).cpu().numpy()
        for b, (k, rows, cols, moved) in enumerate(batch):
            Sk = Sb[b, : len(rows), : len(cols)]
            S[k, cols] = Sk[0]
            local[k] = (moved[1:], cols, Sk[1:], rows[1:], Sk[0])
        return fd, S, local

    def _transfer(self, frame, scene, crop, local: list, det: GraspGroup, ds, dg, T_cam=None) -> GraspGroup:
        """output=transfer: each target's estimate moved by the motion its context matches agree on
        (then aligned to the cloud with ``align_dist``; T_cam (4, 4) moves this frame's points into
        the reference camera's frame, None when they are there)."""
        from .transfer import estimate_motion, mutual_matches

        K = len(self.targets)
        self.last_pose = [None] * K
        self.last_best = np.zeros(K)
        found, poses = [], []
        for k in range(K):
            if local[k] is None:
                continue
            placed, cols, Sk = local[k][:3]
            rows, mcols = mutual_matches(Sk) if self.cfg.transfer_mutual else (np.arange(len(Sk)), Sk.argmax(1))
            src, dst = placed[rows], det[cols[mcols]]
            rot = self.cfg.transfer_rotation == "pairs"
            m = estimate_motion(src[:, :3, 3], dst.translations, self.cfg.transfer_inlier,
                                R_src=src[:, :3, :3] if rot else None, R_dst=dst.rotation_matrices if rot else None)
            if m is None or m.inliers < self.cfg.transfer_min_inliers:
                continue
            found.append(k)
            poses.append(m.T @ self.predicted[k])
            self.last_best[k] = m.inliers
        if self.aligner is not None:
            found, poses = self._align(frame, found, poses, T_cam, local, det)
        if not found:
            self._advance(found, None, None)
            return GraspGroup.empty()
        found_a = np.asarray(found)
        R, t = np.stack(poses)[:, :3, :3], np.stack(poses)[:, :3, 3]
        if self.cfg.refine:
            import torch

            near = np.linalg.norm(t[:, None] - det.translations[None], axis=-1).argmin(1)
            seeds = None if ds is None else ds[:, torch.as_tensor(near, device=self.device)]
            cur = self._feats(scene, crop, GraspGroup.from_parts(R, t), seeds, dg)[0]
            R, t = self._refine(frame, scene, crop, found_a, cur, R, t, seeds, dg)
        self._advance(found, R, t)
        shown = self.last_best[found_a] >= self.cfg.transfer_output_inliers
        for j in np.nonzero(shown)[0]:
            self.last_pose[found[j]] = (R[j], t[j])
        if not shown.any():
            return GraspGroup.empty()
        return self.targets[found_a[shown]].with_poses(_poses(R[shown], t[shown])).with_columns(
            scores=self.last_best[found_a[shown]], object_ids=-1, track_ids=self.ids[found_a[shown]])

    def _align(self, frame, found: list, poses: list, T_cam, local: list, det: GraspGroup) -> tuple[list, list]:
        """align_dist: the poses (4, 4) of targets ``found`` refined by ICP of their reference
        neighbourhoods (the transferred pose stays where the fit is poor); with ``align_rescue``,
        targets without enough context support are aligned from their last estimate and found
        when the fit reaches it; with ``align_hypotheses``, those that still are not are aligned
        from the motions their best matches imply, the best fit found at ``align_rescue`` again.
        Returns the found targets and their poses, in target order."""
        pts = transform_points(np.eye(4) if T_cam is None else T_cam, frame.points)  # (N, 3) float64
        start = dict(zip(found, poses))
        rescue = [k for k in range(len(self.targets)) if k not in start] if self.cfg.align_rescue > 0 else []
        ks = list(start) + rescue
        if not ks:
            return [], []
        init = np.stack([start.get(k, self.predicted[k]) for k in ks]) @ np.linalg.inv(self.ref_poses[ks])
        need = [self.cfg.align_min_fitness if k in start else self.cfg.align_rescue for k in ks]
        out = self._fit(pts, ks, init, need)
        for k in start:
            out.setdefault(k, start[k])
        missing = [k for k in rescue if k not in out]
        hyp = [(k, T) for k in missing for T in self._hypotheses(k, local[k], det)]
        if hyp:
            need_h = self.cfg.align_hypothesis_fitness or self.cfg.align_rescue
            out.update(self._fit(pts, [k for k, _ in hyp], np.stack([T for _, T in hyp]), [need_h] * len(hyp)))
        order = sorted(out)
        return order, [out[k] for k in order]

    def _fit(self, pts: np.ndarray, ks: list, motions: np.ndarray, need: list) -> dict:
        """ICP of targets ks' neighbourhoods from motions (len(ks), 4, 4) onto pts (N, 3); per target
        the best fit reaching its ``need``, as {target: pose (4, 4)} (its fitness kept in last_best)."""
        a = self.aligner.align(pts, np.asarray(ks, dtype=int), motions)
        out, best = {}, {}
        for j, k in enumerate(ks):
            if a.fitness[j] >= need[j] and a.fitness[j] > best.get(k, -1.0):
                out[k], best[k] = a.T[j] @ self.ref_poses[k], float(a.fitness[j])
        for k, f in best.items():
            self.last_best[k] = max(self.last_best[k], f)
        return out

    def _hypotheses(self, k: int, loc, det: GraspGroup) -> list[np.ndarray]:
        """Motions (4, 4) from the reference frame that target k's best matches imply (``align_hypotheses``
        of its own top-scoring detections, as many of its context grasps' mutual best matches, the
        gripper flip both ways); [] when off or nothing is near."""
        from tracking_zoo.geometry import flip_grasp_rotation

        from .transfer import mutual_matches

        n = self.cfg.align_hypotheses
        if n <= 0 or loc is None:
            return []
        _, cols, S_ctx, ctx_rows, s_target = loc
        pairs = [(cols[j], k) for j in np.argsort(-s_target, kind="stable")[:n]]
        r, c = mutual_matches(S_ctx)
        top = np.argsort(-S_ctx[r, c], kind="stable")[:n]
        pairs += [(cols[c[i]], ctx_rows[r[i]]) for i in top]
        D = det[np.asarray([d for d, _ in pairs], dtype=int)].poses if pairs else np.zeros((0, 4, 4))
        D_flip = D.copy()
        D_flip[:, :3, :3] = flip_grasp_rotation(D[:, :3, :3])
        out = []
        for d, d_flip, (_, p) in zip(D, D_flip, pairs):
            P_inv = np.linalg.inv(self.ref_poses[p])
            out += [d @ P_inv, d_flip @ P_inv]
        return out

    def _query(self):
        """The side the detections are matched against: (1, K + C, D).

        match_to=reference: the targets' reference features + the reference frame's
        context, fixed for the sequence. match_to=previous: each target tracked in
        the previous frame is represented by its pick there (a lost one by its
        reference features, for re-acquisition), the context is the previous frame's.
        """
        import torch

        if self.cfg.match_to != "previous" or self.prev_context is None:
            return self.ref
        K = len(self.targets)
        rows = [self.ref[0, k] if f is None else f for k, f in enumerate(self.prev_feats)]
        return torch.cat([torch.stack(rows)[None], self.prev_context], 1)[:, : K + self.prev_context.shape[1]]

    def _refine(self, frame, scene, crop, found, cur_feats, R, t, pick_seeds, dg):
        """Refine the current picks of targets ``found`` with their memory; update the pools.

        cur_feats (F, D) the picks' features; R (F, 3, 3), t (F, 3) their poses; pick_seeds
        (1, F, Cd) their detector seed features (or None). Returns refined R, t.
        """
        import torch

        n_hist = self.L - 2
        cur_crops = self._crops(crop, R, t)
        groups: dict[int, list[int]] = {}
        for j, k in enumerate(found):
            groups.setdefault(min(len(self.pools[k]), 1) * n_hist, []).append(j)
        R_out, t_out = R.copy(), t.copy()
        for h, members in groups.items():
            ks = [int(found[j]) for j in members]
            samples = [self.pools[k].sample(h) for k in ks]
            seq = [torch.stack([self.pools[k].feats[i] for i in s] + [cur_feats[j]]) for k, s, j in zip(ks, samples, members)]
            Rs = [np.stack([self.pools[k].R[i] for i in s] + [R[j]]) for k, s, j in zip(ks, samples, members)]
            ts = [np.stack([self.pools[k].t[i] for i in s] + [t[j]]) for k, s, j in zip(ks, samples, members)]
            dev = self.device
            crops = None
            if cur_crops is not None:  # refine_geometry: the targets' reference crops, the frames' crops
                loc = [torch.stack([self.pools[k].crops[i][0] for i in s] + [cur_crops[0][j]]) for k, s, j in zip(ks, samples, members)]
                val = [torch.stack([self.pools[k].crops[i][1] for i in s] + [cur_crops[1][j]]) for k, s, j in zip(ks, samples, members)]
                crops = (self.ref_crops[0][ks], self.ref_crops[1][ks], torch.stack(loc), torch.stack(val))
            rR, rt = self.net.refiner(
                self.ref_targets[ks],
                torch.stack(seq),
                torch.as_tensor(np.stack(Rs), dtype=torch.float32, device=dev),
                torch.as_tensor(np.stack(ts), dtype=torch.float32, device=dev),
                crops=crops,
            )
            rR, rt = rR.double().cpu().numpy(), rt.double().cpu().numpy()
            for b, (k, s, j) in enumerate(zip(ks, samples, members)):
                for i in dict.fromkeys(s):  # refined history replaces the pool's poses
                    first = s.index(i)
                    self.pools[k].R[i], self.pools[k].t[i] = _orthonormal(rR[b, first]), rt[b, first]
                R_out[j], t_out[j] = _orthonormal(rR[b, -1]), rt[b, -1]
        # the refined current grasps, with features recomputed at their refined poses, join the pools
        refined = GraspGroup.from_parts(R_out, t_out)
        fr = self._feats(scene, crop, refined, pick_seeds, dg)[0]
        fc = self._crops(crop, R_out, t_out)
        for j, k in enumerate(found):
            self.pools[k].add(frame.index, fr[j], R_out[j], t_out[j], None if fc is None else (fc[0][j], fc[1][j]))
        return R_out, t_out


def _orthonormal(R: np.ndarray) -> np.ndarray:
    """Nearest rotation (float32 round-off from the network is removed)."""
    U, _, Vt = np.linalg.svd(R)
    out = U @ Vt
    if np.linalg.det(out) < 0:
        U[:, -1] *= -1
        out = U @ Vt
    return out


def _poses(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    from tracking_zoo.geometry import make_pose

    return make_pose(np.stack([_orthonormal(r) for r in R]), t)


__all__ = ["GnnRuntime"]
