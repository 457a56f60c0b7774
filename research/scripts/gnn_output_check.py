"""Which signals tell the gnn hybrid's right outputs from its wrong ones: an analysis with the ground truth.

    python research/scripts/gnn_output_check.py [--config configs/experiment/table1_gnn_graspnet.yaml]
                                          [--splits seen similar novel] [--sequences N] [key=value ...]

The hybrid pipeline runs as configured (refine off, so that each output is the ICP's or the
re-acquisition's pose). Every output for a target that is present in its frame is labelled right
(inside the 3 cm / 30 deg gate of the target's truth) or wrong, and scored by signals a per-output
check could read without the truth:

- ``icp_fitness``: the output's score (the ICP fitness, or the vote count where no ICP ran);
- ``within_3mm`` / ``within_5mm`` / ``within_8mm``: the share of the target's reference neighbourhood,
  placed at the output, within that distance of the cloud (``ReferenceAligner.check``, no ICP);
- ``match_near``: the network's best score, in the target's own row, among the 5 detections nearest
  the output (what the learned correspondences say about the output);
- ``match_top``: the best score in the target's row.

The table gives, per split, each signal's ROC AUC for right against wrong (Mann-Whitney U over both
counts; 0.5 is chance). Ground truth is read here only, after each ``update``; the tracker never sees it.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np
from scipy.stats import mannwhitneyu

from gnn_ceilings import detections_for, outside, truth_sets

SIGNALS = ("icp_fitness", "within_3mm", "within_5mm", "within_8mm", "match_near", "match_top")
CHECKS = {"within_3mm": 0.003, "within_5mm": 0.005, "within_8mm": 0.008}


def recorder(cfg):
    """The hybrid runtime that keeps, per frame, the scores of its follow step and the cloud it aligned to."""
    from tz_gnn.hybrid import HybridRuntime

    class Recorder(HybridRuntime):
        def _follow_scores(self, det, feats):
            self.seen = (super()._follow_scores(det, feats), det)
            return self.seen[0]

        def step(self, det, view):
            self.cloud = view.points
            return super().step(det, view)

    return Recorder(dataclasses.replace(cfg, refine=False))


def signals(rt, ks: list[int], scores: np.ndarray) -> dict[str, np.ndarray]:
    """Each signal (F,) for the outputs of targets ks (F,) with output scores (F,), from the runtime's
    state after the update (its estimates are the outputs, in the reference camera's frame)."""
    E = np.stack([rt.estimate[k] for k in ks])  # (F, 4, 4)
    init = E @ np.linalg.inv(rt.ref_poses[ks])
    out = {"icp_fitness": np.asarray(scores, dtype=float)}
    for name, d in CHECKS.items():
        out[name] = rt.aligner.check(rt.cloud, np.asarray(ks), init, d)
    local, det = rt.seen
    near, top = np.full(len(ks), np.nan), np.full(len(ks), np.nan)
    for i, k in enumerate(ks):
        if local[k] is not None:
            _, cols, _, s = local[k]
            dist = np.linalg.norm(det.translations[cols] - E[i, :3, 3], axis=1)
            near[i], top[i] = s[np.argsort(dist)[:5]].max(), s.max()
    out["match_near"], out["match_top"] = near, top
    return out


def run_split(cfg, trk_cfg, dataset, split: str, sequences: int | None, steps: int) -> tuple[np.ndarray, dict]:
    """(right (F,) bool, {signal: (F,)}) over the present targets' outputs of a split's sequences."""
    dataset.prepare(split)
    seqs = dataset.sequences(split)[:sequences]
    dets = detections_for(cfg, dataset, split, seqs)
    right, sig = [], {s: [] for s in SIGNALS}
    for seq in seqs:
        truth, refs = seq.truth(), seq.references
        rt = recorder(trk_cfg)
        for j, frame in enumerate(seq.frames()):
            d = dets[seq.name][j]
            if j == 0:
                rt.reset(frame, d, refs)
                continue
            out = rt.update(frame, d)
            sets = truth_sets(truth, j, len(refs), steps)
            keep = [i for i, k in enumerate(out.track_ids) if sets[int(k)] is not None]
            if not keep:
                continue
            ks = [int(out.track_ids[i]) for i in keep]
            right += [not outside(sets[k], out, i) for i, k in zip(keep, ks)]
            for name, v in signals(rt, ks, out.scores[keep]).items():
                sig[name].append(v)
        print(f"{split}/{seq.name}: {len(right)} outputs", file=sys.stderr, flush=True)
    return np.asarray(right, bool), {s: np.concatenate(v) if v else np.zeros(0) for s, v in sig.items()}


def auc(right: np.ndarray, values: np.ndarray) -> float:
    """ROC AUC of values for right against wrong (NaN values dropped; NaN when a class is empty)."""
    ok = np.isfinite(values)
    pos, neg = values[ok & right], values[ok & ~right]
    if not len(pos) or not len(neg):
        return float("nan")
    return float(mannwhitneyu(pos, neg).statistic / (len(pos) * len(neg)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="configs/experiment/table1_gnn_graspnet.yaml")
    ap.add_argument("--splits", nargs="*", default=["seen", "similar", "novel"])
    ap.add_argument("--sequences", type=int, default=None, help="the first N sequences of each split (default: all)")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    from tracking_zoo.config import build, compose, plugin_config
    from tracking_zoo.eval.settings import EvalConfig

    extra = [f"dataset.splits.{s}.sequences={args.sequences}" for s in args.splits] if args.sequences else []
    cfg = compose(args.config, args.overrides + extra)
    trk_cfg = plugin_config("tracker", cfg.tracker)[1]
    if trk_cfg.pipeline != "hybrid" or trk_cfg.hybrid.align.dist <= 0:
        raise SystemExit(f"{args.config}: the check needs the hybrid pipeline with ICP (tracker.pipeline=hybrid, tracker.hybrid.align.dist > 0)")
    dataset = build("dataset", cfg.dataset)
    res = {s: run_split(cfg, trk_cfg, dataset, s, args.sequences, EvalConfig().revolution_steps) for s in args.splits}
    n = f"{args.sequences} seq." if args.sequences else "all seq."
    print("| signal | " + " | ".join(f"{s} ({n})" for s in args.splits) + " |")
    print("|---|" + "---|" * len(args.splits))
    print("| present targets' outputs: right / all | " + " | ".join(f"{int(r.sum())} / {len(r)}" for r, _ in res.values()) + " |")
    for name in SIGNALS:
        print(f"| `{name}` AUC | " + " | ".join(f"{auc(r, v[name]):.2f}" for r, v in res.values()) + " |")


if __name__ == "__main__":
    main()
