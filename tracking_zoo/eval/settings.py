"""The ``eval`` block of an experiment config (validated against :class:`EvalConfig`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class EvalConfig:
    """Options of the tracking evaluation.

    record: write ``recording.rrd`` (rerun) in the run folder.
    record_points: points of the cloud kept per recorded frame (random subsample).
    record_sequences: sequences recorded per split (the first ones); -1 = all.
    bootstrap_samples: resamples of the 95% bootstrap interval of MGTA over sequences.
    detection_cache: reuse / store detections under ``$TRACKING_ZOO_DATA/detections``.
    revolution_steps: samples of a revolution symmetry when building the ground-truth set.
    per_output: also write ``per_output.csv``, a row per target and counted frame where the
        target is present or has an output (:class:`tracking_zoo.eval.metrics.TargetFrame`),
        for error analyses that need ground truth (``research/scripts/output_errors.py``).
    protocol: which protocol the headline keys of ``summary.json`` report (``mgta``,
        ``mgta_ci95``, the errors and counts): ``strict`` (this project's) or ``published``
        (:mod:`tracking_zoo.eval.published`); both are always computed.
    export: also write ``outputs.npz``, every frame's outputs and truths (:mod:`tracking_zoo.eval.export`).
    """

    record: bool = True
    record_points: int = 2000
    record_sequences: int = 2
    bootstrap_samples: int = 1000
    detection_cache: bool = True
    revolution_steps: int = 72
    per_output: bool = False
    protocol: str = "strict"
    export: bool = False
