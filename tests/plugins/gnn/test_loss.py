import math

import numpy as np
import pytest
import torch

from tz_gnn.loss import contrastive_loss, rotation_loss, transformation_loss


def test_single_positive_is_cross_entropy_at_tau():
    S = torch.tensor([[[0.2, 0.0]]])
    lab = torch.tensor([[[True, False]]])
    expected = math.log(math.exp(2) + 1) - 2  # tau = 0.1
    assert contrastive_loss(S, lab, tau=0.1).item() == pytest.approx(expected, rel=1e-5)


def test_multiple_positives_average_and_rows_without_positives_are_ignored():
    S = torch.tensor([[[0.5, 0.5, 0.0], [0.9, -0.2, 0.3]]])
    lab = torch.tensor([[[True, True, False], [False, False, False]]])
    expected = math.log(2 * math.exp(5) + 1) - 5
    assert contrastive_loss(S, lab, tau=0.1).item() == pytest.approx(expected, rel=1e-5)


def test_scores_are_clamped_and_no_positive_gives_zero():
    S = torch.tensor([[[3.0, -4.0]]], dtype=torch.float64)
    lab = torch.tensor([[[True, False]]])
    assert contrastive_loss(S, lab).item() == pytest.approx(math.log(1 + math.exp(-20)), abs=1e-7)
    assert contrastive_loss(S, torch.zeros_like(lab)).item() == 0.0


def _rz(deg):
    a = np.deg2rad(deg)
    return torch.tensor([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]], dtype=torch.float64)


def test_rotation_term_is_flip_aware():
    I = torch.eye(3, dtype=torch.float64)
    F = torch.diag(torch.tensor([1.0, -1.0, -1.0], dtype=torch.float64))
    assert rotation_loss(I, I).item() == pytest.approx(0.0)
    assert rotation_loss(I, F).item() == pytest.approx(0.0, abs=1e-12)  # the gripper turned by pi is the same grasp
    # Rz(90) - I has Frobenius norm 2; the flipped alternative is farther (sqrt 8)
    assert rotation_loss(I, _rz(90)).item() == pytest.approx(2.0)


def test_transformation_loss_sums_rotation_and_translation_means():
    I = torch.eye(3, dtype=torch.float64).expand(2, 3, 3)
    Rg = torch.stack([_rz(90), torch.eye(3, dtype=torch.float64)])
    tp = torch.zeros(2, 3, dtype=torch.float64)
    tg = torch.tensor([[0.03, 0.04, 0.0], [0.0, 0.0, 0.01]], dtype=torch.float64)
    assert transformation_loss(I, tp, Rg, tg).item() == pytest.approx((2.0 + 0.0) / 2 + (0.05 + 0.01) / 2)
    mask = torch.tensor([False, True])
    assert transformation_loss(I, tp, Rg, tg, mask).item() == pytest.approx(0.01)
    assert transformation_loss(I, tp, Rg, tg, torch.zeros(2, dtype=torch.bool)).item() == 0.0
