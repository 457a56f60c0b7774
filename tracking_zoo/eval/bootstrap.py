"""95% bootstrap interval of MGTA over sequences."""

from __future__ import annotations

import numpy as np


def mgta(errors: float, num_gt: float) -> float:
    """1 - errors / num_gt, NaN when num_gt is 0."""
    return 1.0 - errors / num_gt if num_gt > 0 else float("nan")


def bootstrap_mgta_ci(
    errors: np.ndarray, num_gt: np.ndarray, samples: int = 1000, seed: int = 0, level: float = 0.95
) -> tuple[float, float]:
    """Percentile bootstrap interval of MGTA over sequences.

    errors (S,): FN + FP + IDSW per sequence; num_gt (S,). Sequences are resampled
    with replacement (pairs kept together); MGTA of a resample is the ratio of
    sums. scipy.stats.bootstrap computes it. With fewer than 2 sequences the
    interval collapses to the point estimate.
    """
    from scipy.stats import bootstrap

    errors = np.asarray(errors, dtype=np.float64)
    num_gt = np.asarray(num_gt, dtype=np.float64)
    point = mgta(errors.sum(), num_gt.sum())
    if len(errors) < 2 or not np.isfinite(point) or samples < 1:
        return point, point

    def stat(e: np.ndarray, g: np.ndarray, axis: int = -1) -> np.ndarray:
        gs = g.sum(axis=axis)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(gs > 0, 1.0 - e.sum(axis=axis) / np.where(gs > 0, gs, 1.0), np.nan)

    res = bootstrap(
        (errors, num_gt), stat, n_resamples=samples, paired=True, vectorized=True,
        confidence_level=level, method="percentile", rng=np.random.default_rng(seed),
    )
    lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
    return lo, hi


def bootstrap_mean_ci(values: np.ndarray, samples: int = 1000, seed: int = 0, level: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap interval of the unweighted mean of per-sequence values (S,)
    (the published protocol's MGTA); collapses to the mean with fewer than 2 values."""
    from scipy.stats import bootstrap

    values = np.asarray(values, dtype=np.float64)
    point = float(values.mean()) if values.size else float("nan")
    if len(values) < 2 or not np.isfinite(point) or samples < 1 or np.ptp(values) == 0:
        return point, point
    res = bootstrap((values,), np.mean, n_resamples=samples, vectorized=True, confidence_level=level,
                    method="percentile", rng=np.random.default_rng(seed))
    return float(res.confidence_interval.low), float(res.confidence_interval.high)
