"""Inference: camera-frame cloud -> table frame -> network -> best grasps (graspnet layout) -> camera frame."""

from __future__ import annotations

import numpy as np
import torch

import tracking_zoo as tz
from tracking_zoo.conventions import PANDA_MAX_WIDTH
from tracking_zoo.devices import resolve_device
from tracking_zoo.errors import ConfigError, InputError
from tracking_zoo.geometry import invert_pose
from tracking_zoo.live.camera import table_camera_pose

from . import Config
from . import weights as weights_io
from .convert import from_network, to_graspnet
from .model import NetOutput

TABLE_FRAMES = ("fit", "camera_pose")
BACKENDS = ("torch", "onnx")


def check_config(cfg: Config) -> None:
    """Raise ConfigError for values the detector cannot work with."""
    if not 1 <= cfg.num_grasps <= cfg.num_samples:
        raise ConfigError(f"detector.num_grasps must be in [1, detector.num_samples = {cfg.num_samples}], got {cfg.num_grasps}")
    if cfg.num_samples < 128:
        raise ConfigError(f"detector.num_samples must be >= 128 (the network's coarsest level), got {cfg.num_samples}")
    if cfg.num_points < cfg.num_samples:
        raise ConfigError(f"detector.num_points ({cfg.num_points}) must be >= detector.num_samples ({cfg.num_samples})")
    if cfg.table_frame not in TABLE_FRAMES:
        raise ConfigError(f"detector.table_frame must be one of {', '.join(TABLE_FRAMES)}, got {cfg.table_frame!r}")
    if not 0.0 <= cfg.width_margin <= PANDA_MAX_WIDTH:
        raise ConfigError(f"detector.width_margin must be in [0, {PANDA_MAX_WIDTH}] m, got {cfg.width_margin}")
    if cfg.backend not in BACKENDS:
        raise ConfigError(f"detector.backend must be one of {', '.join(BACKENDS)}, got {cfg.backend!r}")
    if cfg.threads < 0:
        raise ConfigError(f"detector.threads must be >= 0 (0 = torch's default), got {cfg.threads}")


def table_from_camera(frame: tz.Frame, cfg: Config) -> np.ndarray:
    """(4, 4) table-from-camera transform (table frame: z up, the table top at z = 0) of a frame:
    from a plane fit (tracking_zoo.live.camera.table_camera_pose) or its camera_pose (module docs)."""
    if cfg.table_frame == "fit":
        return table_camera_pose(frame.points, cfg.seed)
    return np.asarray(frame.camera_pose, np.float64)


class ContactGraspNetRuntime:
    """The loaded network on its device, with the detector config."""

    def __init__(self, cfg: Config) -> None:
        check_config(cfg)
        self.cfg = cfg
        # ONNX Runtime runs here on the CPU: "auto" means the CPU for it
        self.device = resolve_device("cpu" if cfg.backend == "onnx" and cfg.device == "auto" else cfg.device,
                                     "detector.device")
        if cfg.threads > 0:
            torch.set_num_threads(cfg.threads)
        self.net = weights_io.load(cfg.weights, cfg.weights_sha256 or None).to(self.device)
        if cfg.backend == "onnx":
            if self.device.type != "cpu":
                raise ConfigError(f"detector.backend=onnx runs on the CPU; detector.device is {cfg.device!r}")
            from .onnx_backend import OnnxNetwork

            self.net = OnnxNetwork(self.net, weights_io.weights_digest(cfg.weights, cfg.weights_sha256), cfg.threads)

    @torch.no_grad()
    def forward(self, points: np.ndarray, sample: np.ndarray | None = None) -> NetOutput:
        """The network on a table-frame cloud (N, 3) (all of it: no subsampling here)."""
        pos = torch.as_tensor(np.asarray(points, np.float32), device=self.device)
        idx = None if sample is None else torch.as_tensor(np.asarray(sample, np.int64))
        return self.net(pos, idx, self.cfg.num_samples)

    def detect(self, frame: tz.Frame) -> tz.Detections:
        """Best-first grasps (camera frame), their point features (M', 128) and the global feature (128,)."""
        cfg = self.cfg
        pts = np.asarray(frame.points, np.float64)
        if len(pts) < cfg.num_samples:
            raise InputError(f"contact_graspnet: the cloud has {len(pts)} points, fewer than detector.num_samples "
                             f"= {cfg.num_samples}")
        # Random order, subsampled to num_points: the grouping joins centre i to input point i
        # (model.py), and the network was trained on clouds in random order.
        pts = pts[np.random.default_rng(cfg.seed).permutation(len(pts))[: cfg.num_points]]
        T = table_from_camera(frame, cfg)
        out = self.forward(pts @ T[:3, :3].T + T[:3, 3])
        scores = torch.sigmoid(out.logits).cpu().numpy().astype(np.float64)
        contacts = out.points.cpu().numpy().astype(np.float64)
        feats = out.features.float().cpu().numpy()
        global_feature = feats.max(0)
        keep = np.arange(len(contacts)) if cfg.min_height is None else np.nonzero(contacts[:, 2] >= cfg.min_height)[0]
        order = keep[np.argsort(-scores[keep], kind="stable")][: cfg.num_grasps]
        g = from_network(contacts[order], out.approach.cpu().numpy()[order], out.baseline.cpu().numpy()[order],
                         out.width.cpu().numpy()[order], scores[order])
        grasps = to_graspnet(g, cfg.width_margin).transform(invert_pose(T))
        return tz.Detections(grasps, np.ascontiguousarray(feats[order]), global_feature)
