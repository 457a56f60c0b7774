"""Detector plugin ``graspnet``: the GraspNet-1Billion baseline in pure PyTorch.

The network (PointNet++ backbone, ApproachNet, CloudCrop, OperationNet,
ToleranceNet), its label processing, loss and decoding follow graspnet-baseline
(``official-code-notes.md`` section 2) with the CUDA operators replaced by
:mod:`tracking_zoo.pointnet`. It runs on CPU by default and on CUDA when
``device: cuda``. Detections carry the seed features (M, 256) and the scene's
global feature (256,) (max-pooled SA4 features) for trackers to reuse.

This file holds only the config dataclasses and the plugin class; torch and
open3d load in the submodules when the detector is built or trained.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import tracking_zoo as tz

if TYPE_CHECKING:
    from omegaconf import DictConfig

DEFAULT_CHECKPOINT = "checkpoints/graspnet/graspnet.pt"


@dataclass
class NetConfig:
    """Sizes of the network. Widths, views, angles and depths are the architecture (a checkpoint
    fixes them); point counts, radii and sample counts are stored with it as its training values."""

    num_views: int = 300
    num_angles: int = 12
    num_depths: int = 4
    sa_npoints: list[int] = field(default_factory=lambda: [2048, 1024, 512, 256])
    sa_radii: list[float] = field(default_factory=lambda: [0.04, 0.1, 0.2, 0.3])
    sa_nsamples: list[int] = field(default_factory=lambda: [64, 32, 16, 16])
    sa_mlps: list[list[int]] = field(
        default_factory=lambda: [[64, 64, 128], [128, 128, 256], [128, 128, 256], [128, 128, 256]]
    )
    fp_mlps: list[list[int]] = field(default_factory=lambda: [[256, 256], [256, 256]])
    crop_radius: float = 0.05
    crop_hmin: float = -0.02
    crop_hmax: list[float] = field(default_factory=lambda: [0.01, 0.02, 0.03, 0.04])
    crop_nsample: int = 64
    crop_mlp: list[int] = field(default_factory=lambda: [64, 128, 256])


#: NetConfig fields that define the weights' shapes and meaning; a checkpoint must match them.
ARCHITECTURE_KEYS = ("num_views", "num_angles", "num_depths", "sa_mlps", "fp_mlps", "crop_mlp", "crop_hmax")


@dataclass
class Config:
    """Detector settings.

    num_grasps: M, the number of seeds and so of grasps out (one per seed).
    checkpoint: weights file, relative to the repository root unless absolute.
    num_points: the cloud is randomly subsampled to this many points first (CPU speed).
    sa1_npoint: SA1 centres (raised to num_grasps when smaller); SA2 = num_grasps.
    sa_nsamples / crop_nsample: grouping sizes at inference (null = the checkpoint's).
    remove_background: grasps on seeds the network calls background are rejected.
    collision_thresh: model-free collision filter threshold (<= 0 disables);
    collision_voxel, approach_dist: its voxel size and approach clearance, m.
    drop_rejected: drop rejected grasps (fewer than M out) instead of keeping them
    last with score -1 (so trackers always get M grasps with aligned features).
    nms: apply GraspGroup.nms (3 cm, 30 deg) to the output.
    """

    num_grasps: int = 1024
    checkpoint: str = DEFAULT_CHECKPOINT
    device: str = "cpu"
    num_points: int = 8000
    sa1_npoint: int = 1024
    sa_nsamples: list[int] | None = None
    crop_nsample: int | None = None
    remove_background: bool = True
    collision_thresh: float = 0.01
    collision_voxel: float = 0.01
    approach_dist: float = 0.05
    drop_rejected: bool = False
    nms: bool = False
    seed: int = 0
    threads: int = 0  # torch CPU threads; 0 = leave torch's default


@dataclass
class TrainConfig:
    """The ``train`` block of ``configs/train/graspnet.yaml``.

    out: checkpoint folder (relative to the repo root); resumes from its ``last.pt``.
    data: cached training set folder (relative to $TRACKING_ZOO_DATA unless absolute),
    generated on first use from moving_synth scenes of the ``objects`` set
    (``train_scenes`` x ``frames_per_scene`` training frames, the same for val).
    Stops at max_steps, after max_hours of training time, or after ``patience``
    validations without a better val AP.
    """

    out: str = "checkpoints/graspnet"
    data: str = "graspnet_train/v1"
    objects: str = "train"
    train_scenes: int = 120
    val_scenes: int = 8
    frames_per_scene: int = 4
    max_steps: int = 20000
    max_hours: float = 2.5
    batch_size: int = 2
    lr: float = 1e-3
    lr_decay_steps: list[int] = field(default_factory=lambda: [8000, 12000, 16000])
    num_points: int = 8000
    val_every: int = 250
    val_frames: int = 32
    save_every: int = 50
    patience: int = 6
    device: str = "auto"  # "auto" = cuda when available
    threads: int = 1
    seed: int = 0
    rerun: bool = True
    net: NetConfig = field(
        default_factory=lambda: NetConfig(sa_npoints=[1024, 512, 256, 128], sa_nsamples=[16, 16, 8, 8], crop_nsample=16)
    )


class GraspNetDetector(tz.Detector):
    """GraspNet-baseline detector: a cloud in, M grasps + seed features (M, 256) + global feature (256,) out."""

    name: ClassVar[str] = "graspnet"
    Config: ClassVar[type] = Config
    TrainConfig: ClassVar[type] = TrainConfig

    def __init__(self, cfg: Config) -> None:
        super().__init__(cfg)
        from .detector import GraspNetRuntime

        self._runtime = GraspNetRuntime(cfg)

    def detect(self, frame: tz.Frame) -> tz.Detections:
        """Grasps for one frame, best first, with per-grasp seed features and the global feature."""
        return self._runtime.detect(frame)

    @property
    def device(self) -> Any:
        """The torch device the network runs on (``detector.device``, ``auto`` resolved)."""
        return self._runtime.device

    @classmethod
    def train(cls, config: DictConfig) -> Path:
        """Train on the cached moving_synth training set; returns the checkpoint path (``tz train``)."""
        from .train import train

        return train(config)


@tz.hookimpl
def register_detectors(register) -> None:
    register(GraspNetDetector)
