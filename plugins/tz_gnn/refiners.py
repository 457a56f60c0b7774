"""The refinement step of both pipelines, one strategy object per tracker (``tracker.refine``, ``tracker.refiner``).

``build_refinement`` picks it once, when the tracker is built: :class:`NoRefinement`
(``refine: false``), :class:`MemoryRefinement` (``refiner.kind: memory``, the paper's
memory-augmented refiner, ``refine.py``) or :class:`GeometryRefinement` (``refiner.kind:
geometry``, the learned local registration of ``geo_refine.py``). A pipeline hands it the
poses of the targets it found this frame and gets them back refined; ``start`` is called at
every ``reset`` with the new sequence's reference side.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from tracking_zoo.geometry import make_pose
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.paths import resolve_path

# () -> (features (F, D) of the poses handed over, their detector seed features (1, F, Cd) or None)
CurrentFeatures = Callable[[], tuple]


class Pool:
    """Bounded memory of one target: frame indices, features (D,), rotations (3, 3), translations (3,)."""

    def __init__(self, size: int) -> None:
        self.size = max(2, size)
        self.frames: list[int] = []
        self.feats: list = []
        self.R: list = []
        self.t: list = []

    def __len__(self) -> int:
        return len(self.frames)

    def add(self, frame: int, feat, R, t) -> None:
        """Append an entry; a full pool first drops every other entry (uniform in time, the newest kept)."""
        if len(self.frames) >= self.size:
            keep = list(range(len(self.frames) - 1, -1, -2))[::-1]
            for name in ("frames", "feats", "R", "t"):
                setattr(self, name, [getattr(self, name)[i] for i in keep])
        self.frames.append(frame)
        self.feats.append(feat)
        self.R.append(R)
        self.t.append(t)

    def sample(self, n: int) -> list[int]:
        """n pool indices spread uniformly over the stored past, oldest first, repeated when short."""
        if not self.frames or n <= 0:
            return []
        return [int(i) for i in np.linspace(0, len(self.frames) - 1, n).round()]


class NoRefinement:
    """``refine: false``: the poses stay as the pipeline found them."""

    needs_cloud = False  # whether ``refine`` reads the frame's cloud (view.points)

    def start(self, core, frame) -> None:
        """Nothing is kept from the reference frame."""

    def refine(self, core, view, found: np.ndarray, R: np.ndarray, t: np.ndarray,
               current: CurrentFeatures) -> tuple[np.ndarray, np.ndarray]:
        """R (F, 3, 3), t (F, 3) of targets ``found`` (F,), unchanged."""
        return R, t


class MemoryRefinement(NoRefinement):
    """The paper's memory-augmented refiner (section 4.3): per target a bounded pool of (frame index,
    feature, refined pose); each frame the current pose and a sample of the pool pass through the
    network's temporal refiner (weights in ``tracker.checkpoint``), whose refined history replaces
    the pool's poses and whose refined current pose, with its features recomputed there, joins the pool."""

    def __init__(self, memory_size: int) -> None:
        self.memory_size = memory_size
        self.pools: list[Pool] = []

    def start(self, core, frame) -> None:
        """One empty pool per target of the new sequence."""
        self.pools = [Pool(self.memory_size) for _ in range(len(core.targets))]

    def refine(self, core, view, found, R, t, current):
        """The poses R (F, 3, 3), t (F, 3) of targets ``found`` refined with their memory; the pools updated.
        ``current()`` gives the poses' features (F, D) and detector seed features (1, F, Cd) or None."""
        import torch

        cur_feats, seeds = current()
        n_hist = core.L - 2
        groups: dict[int, list[int]] = {}
        for j, k in enumerate(found):
            groups.setdefault(min(len(self.pools[k]), 1) * n_hist, []).append(j)
        R_out, t_out = R.copy(), t.copy()
        dev = core.device
        for h, members in groups.items():
            ks = [int(found[j]) for j in members]
            samples = [self.pools[k].sample(h) for k in ks]
            seq = [torch.stack([self.pools[k].feats[i] for i in s] + [cur_feats[j]]) for k, s, j in zip(ks, samples, members)]
            Rs = [np.stack([self.pools[k].R[i] for i in s] + [R[j]]) for k, s, j in zip(ks, samples, members)]
            ts = [np.stack([self.pools[k].t[i] for i in s] + [t[j]]) for k, s, j in zip(ks, samples, members)]
            rR, rt = core.net.refiner(
                core.ref_targets[ks],
                torch.stack(seq),
                torch.as_tensor(np.stack(Rs), dtype=torch.float32, device=dev),
                torch.as_tensor(np.stack(ts), dtype=torch.float32, device=dev),
            )
            rR, rt = rR.double().cpu().numpy(), rt.double().cpu().numpy()
            for b, (k, s, j) in enumerate(zip(ks, samples, members)):
                for i in dict.fromkeys(s):  # refined history replaces the pool's poses
                    first = s.index(i)
                    self.pools[k].R[i], self.pools[k].t[i] = orthonormal(rR[b, first]), rt[b, first]
                R_out[j], t_out[j] = orthonormal(rR[b, -1]), rt[b, -1]
        # the refined current grasps, with features recomputed at their refined poses, join the pools
        fr = core.features_of(view, GraspGroup.from_parts(R_out, t_out), seeds)[0]
        for j, k in enumerate(found):
            self.pools[k].add(view.frame.index, fr[j], R_out[j], t_out[j])
        return R_out, t_out


class GeometryRefinement(NoRefinement):
    """The geometric refiner (``geo_refine.py``): each output corrected by registering the target's
    reference crop (its reference neighbourhood, in its reference grasp's frame) onto the frame's
    cloud around it; the network is loaded once, the crops are taken at every ``start``."""

    needs_cloud = True

    def __init__(self, checkpoint: str, device) -> None:
        from .geo_refine import load_geo_refiner

        self.net = load_geo_refiner(resolve_path(checkpoint), "tracker.refiner.geometry_checkpoint").to(device)
        self.device = device
        self.apply = None  # geo_refine.GeometricRefinement of the sequence

    def start(self, core, frame) -> None:
        """Every target's reference crop from the core's reference neighbourhoods of ``frame``."""
        from .geo_refine import POINTS, GeometricRefinement, crop_in_frame

        self.aligner = core.reference_aligner(frame)
        radius = core.cfg.inputs.neighbourhood_radius
        rng = np.random.default_rng(0)
        crops = [crop_in_frame(np.asarray(src.points), pose, radius + 1e-6, POINTS, rng)
                 for src, pose in zip(self.aligner.sources, core.targets.poses)]
        self.apply = GeometricRefinement(self.net, crops, 1, self.device)

    def refine(self, core, view, found, R, t, current):
        """The poses R (F, 3, 3), t (F, 3) of targets ``found`` corrected against the frame's cloud."""
        out = self.apply(self.aligner.surroundings(view.points), np.asarray(found), make_pose(R, t),
                         seed=1000 + view.frame.index)
        return out[:, :3, :3], out[:, :3, 3]


def build_refinement(cfg, device) -> NoRefinement:
    """The refinement strategy of tracker config ``cfg`` (a ``TrackerConfig``) on ``device``."""
    if not cfg.refine:
        return NoRefinement()
    if cfg.refiner.kind == "geometry":
        return GeometryRefinement(cfg.refiner.geometry_checkpoint, device)
    return MemoryRefinement(cfg.refiner.memory_size)


def orthonormal(R: np.ndarray) -> np.ndarray:
    """Nearest rotation (float32 round-off from the network is removed)."""
    U, _, Vt = np.linalg.svd(R)
    out = U @ Vt
    if np.linalg.det(out) < 0:
        U[:, -1] *= -1
        out = U @ Vt
    return out


__all__ = ["GeometryRefinement", "MemoryRefinement", "NoRefinement", "Pool", "build_refinement", "orthonormal"]
