"""The whole gnn network: grasp features + attentional GNN + refiner, built from a ModelConfig."""

from __future__ import annotations

from dataclasses import asdict

import torch
from torch import nn

from .attention import AttentionalGNN, correspondence_scores
from .features import GraspFeatureNet
from .refine import Refiner
from .settings import ModelConfig


class GnnNet(nn.Module):
    """Holds ``features`` (GraspFeatureNet), ``gnn`` (AttentionalGNN) and ``refiner`` (Refiner)."""

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.cfg = cfg
        self.features = GraspFeatureNet(
            cfg.part_dim, cfg.model_dim, cfg.crop_samples, cfg.crop_radius, cfg.crop_hmin, cfg.crop_hmax,
            cfg.detector_feature_dim, cfg.detector_feature_log,
        )
        self.gnn = AttentionalGNN(cfg.model_dim, cfg.rounds, cfg.heads)
        self.refiner = Refiner(cfg.model_dim, cfg.temporal_dim, cfg.temporal_layers, cfg.temporal_heads)

    def match(self, fa: torch.Tensor, fb: torch.Tensor, valid_a: torch.Tensor | None = None,
              valid_b: torch.Tensor | None = None) -> torch.Tensor:
        """Correspondence scores (B, Na, Nb) between feature sets fa (B, Na, D) and fb (B, Nb, D);
        valid_a (B, Na) / valid_b (B, Nb) mark the real entries of padded sets (scores of padding are junk)."""
        da, db = self.gnn(fa, fb, valid_a, valid_b)
        return correspondence_scores(da, db)

    def arch(self) -> dict:
        """The architecture as a plain dict (stored in checkpoints)."""
        return asdict(self.cfg)


def count_parameters(model: nn.Module) -> int:
    """Number of parameters."""
    return sum(p.numel() for p in model.parameters())
