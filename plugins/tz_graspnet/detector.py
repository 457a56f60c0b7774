"""Inference: frame -> sampled cloud -> network -> decoded grasps -> background/collision rejection."""

from __future__ import annotations


import numpy as np
import torch

import tracking_zoo as tz
from tracking_zoo.errors import ConfigError
from tracking_zoo.geometry import nms_indices
from tracking_zoo.devices import resolve_device
from tracking_zoo.paths import resolve_path

from . import Config
from . import checkpoint as ckpt_io
from .collision import collision_mask
from .decode import pred_decode
from .model import GraspNet


def sample_indices(n: int, k: int, rng: np.random.Generator) -> np.ndarray:
    """k indices into n points: a random subset, or all plus repeats when n < k (graspnet's sampling)."""
    if n >= k:
        return rng.choice(n, k, replace=False)  # random order: queries keep the first hits in order
    return np.concatenate([np.arange(n), rng.choice(n, k - n, replace=True)])


class GraspNetRuntime:
    """A loaded network on its device, with the detector config's runtime sizes."""

    def __init__(self, cfg: Config, net: GraspNet | None = None) -> None:
        """Load ``cfg.checkpoint``, or use ``net`` as it is (validation during training)."""
        if cfg.num_grasps <= 0:
            raise ConfigError(f"detector.num_grasps must be positive, got {cfg.num_grasps}")
        if cfg.threads > 0:
            torch.set_num_threads(cfg.threads)
        self.cfg = cfg
        self.device = resolve_device(cfg.device, "detector.device")
        if net is None:
            path = resolve_path(cfg.checkpoint)
            blob, net_cfg, self.manifest = ckpt_io.load(path)
            net = GraspNet(net_cfg)
            ckpt_io.load_into(net, blob, str(path))
            net.eval().to(self.device)
        else:
            net_cfg, self.manifest = net.cfg, {}
        self.net = net
        if cfg.sa_nsamples is not None:
            if len(cfg.sa_nsamples) != 4:
                raise ConfigError(f"detector.sa_nsamples must have 4 values, got {list(cfg.sa_nsamples)}")
            for sa, k in zip(self.net.backbone.sa, cfg.sa_nsamples):
                sa.nsample = int(k)
        self.net_cfg = net_cfg
        m = cfg.num_grasps
        self.npoints = [max(cfg.sa1_npoint, m), m, min(m, 512), min(m, 256)]
        if cfg.num_points < self.npoints[0]:
            raise ConfigError(f"detector.num_points ({cfg.num_points}) must be >= the SA1 centres ({self.npoints[0]})")

    @torch.no_grad()
    def forward(self, points: np.ndarray) -> tuple[dict, np.ndarray]:
        """Sampled network pass on one cloud (N, 3) -> (end points, the sampled cloud (n, 3))."""
        rng = np.random.default_rng(self.cfg.seed)
        cloud = np.asarray(points, np.float32)[sample_indices(len(points), self.cfg.num_points, rng)]
        xyz = torch.from_numpy(cloud)[None].to(self.device)
        # background seeds are rejected anyway: their crops are skipped (about half the seeds)
        out = self.net(xyz, npoints=self.npoints, crop_nsample=self.cfg.crop_nsample, objects_only=self.cfg.remove_background)
        return out, cloud

    def detect(self, frame: tz.Frame) -> tz.Detections:
        """Grasps (best first), seed features (M', 256) and global feature (256,) for one frame."""
        grasps, feats, global_feature = self.detect_points(frame.points)
        return tz.Detections(grasps, feats, global_feature)

    def detect_points(self, points: np.ndarray) -> tuple[tz.GraspGroup, np.ndarray, np.ndarray]:
        """Cloud (N, 3) -> (grasps best first, their seed features (M', 256), global feature (256,))."""
        cfg = self.cfg
        out, _ = self.forward(points)
        arr, objectness = pred_decode(out)
        arr, objectness = arr[0], objectness[0]
        feats = out["fp2_features"][0].T.float().cpu().numpy()
        global_feature = out["global_feature"][0].float().cpu().numpy()
        grasps = tz.GraspGroup(arr)
        reject = ~objectness if cfg.remove_background else np.zeros(len(grasps), bool)
        if cfg.collision_thresh > 0:  # only grasps still in the running are tested (about half the seeds)
            alive = np.nonzero(~reject)[0]
            hit = collision_mask(points, grasps[alive], cfg.collision_voxel, cfg.approach_dist, cfg.collision_thresh)
            reject[alive[hit]] = True
        if cfg.drop_rejected:
            keep = np.nonzero(~reject)[0]
        else:
            keep = np.arange(len(grasps))
            grasps = grasps.with_columns(scores=np.where(reject, -1.0, grasps.scores))
        grasps, feats = grasps[keep], feats[keep]
        order = (nms_indices(grasps.scores, grasps.translations, grasps.rotation_matrices) if cfg.nms
                 else np.argsort(-grasps.scores, kind="stable"))
        return grasps[order], np.ascontiguousarray(feats[order]), global_feature
