"""How well the gnn tracker's correspondences survive a gap: match accuracy against the frame gap.

    python research/scripts/bench_gnn_gaps.py [--config configs/experiment/quickstart.yaml] [--split val]
        [--sequences 6] [--gaps 1,3,10,20,39] [key=value ...]

The overrides go to the experiment (for instance ``tracker.inputs.pose_code=false`` or
``tracker.checkpoint=...``). For each gap g, the reference frame's context detections (those the
tracker keeps, on an object) are matched to frame g's detections by the network's correspondence
scores; a match is right when the matched detection's centre lies within 3 cm of where the object's
true motion took the reference detection's centre. Detections come from the detection cache of
``tz run`` (computed and stored when missing). Prints, per gap, the share of right best matches and
the median true displacement. Ground truth is read here only to score.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from gnn_ceilings import detections_for
from tracking_zoo.grasps import GraspGroup

RIGHT_M = 0.03  # a best match within this of the truth-moved reference centre is right


def gap_probe(cfg):
    """A gnn runtime (``tz_gnn`` TrackerConfig ``cfg``) whose ``update`` tracks nothing: it keeps, for each
    reference context detection (``context``, in the reference camera's frame), the index of its best
    match among the frame's kept detections (``best``, (C,)) and those detections (``det``, in the
    reference camera's frame), and ``T_cam`` (4, 4), the frame's camera -> the reference camera."""
    from tz_gnn.hybrid import HybridRuntime

    class GapProbe(HybridRuntime):
        def reset(self, frame, detections, targets):
            super().reset(frame, detections, targets)
            grasps = detections.grasps  # the context: the kept detections after the targets on the reference side
            self.context = grasps[self._kept(frame, grasps)[: len(self.ref_poses) - len(targets)]]

        def step(self, det, view):
            fd = self.features_of(view, det, view.ds)
            self.best = self.net.match(self.ref[:, len(self.targets):], fd)[0].argmax(-1).cpu().numpy()
            self.det = det
            self.T_cam = np.eye(4) if view.T_cam is None else view.T_cam
            return GraspGroup.empty()

    return GapProbe(cfg)


def gap_matches(seq, dets: list, cfg, gaps: list[int]) -> tuple[dict[int, list[float]], dict[int, list[float]]]:
    """For one sequence with its detections per frame: per gap g, whether each matched context
    detection on an object is right (1.0 / 0.0) and how far its object's true motion moved it (m)."""
    from tracking_zoo.eval.metrics import object_under

    probe = gap_probe(cfg)
    frames, truth = list(seq.frames()), seq.truth()
    f0, t0 = frames[0], truth.frames[0]
    probe.reset(f0, dets[0], seq.references)
    under = object_under(f0.points, t0.point_object_ids, probe.context)
    pose0 = {int(i): p for i, p in zip(t0.object_ids, t0.object_poses)}
    right: dict[int, list[float]] = {g: [] for g in gaps}
    moved: dict[int, list[float]] = {g: [] for g in gaps}
    for g in gaps:
        if g >= len(frames) or len(probe.context) == 0:
            continue
        probe.best = None
        probe.update(frames[g], dets[g])
        if probe.best is None:  # no detection kept in frame g
            continue
        tg = truth.frames[g]
        poseg = {int(i): p for i, p in zip(tg.object_ids, tg.object_poses)}
        for r, c in enumerate(probe.best):
            o = int(under[r])
            if o <= 0 or o not in poseg or o not in pose0:
                continue
            motion = probe.T_cam @ poseg[o] @ np.linalg.inv(pose0[o])  # reference camera -> reference camera
            truth_t = motion[:3, :3] @ probe.context.translations[r] + motion[:3, 3]
            right[g].append(float(np.linalg.norm(probe.det.translations[c] - truth_t) <= RIGHT_M))
            moved[g].append(float(np.linalg.norm(truth_t - probe.context.translations[r])))
    return right, moved


def table(right: dict[int, list[float]], moved: dict[int, list[float]]) -> str:
    """One line per gap with matches: the gap, matches, share right, median true displacement (cm)."""
    lines = ["gap  matches  right<=3cm  median displacement (cm)"]
    for g in right:
        if right[g]:
            lines.append(f"{g:>3}  {len(right[g]):>7}  {np.mean(right[g]):>10.2f}  {np.median(moved[g]) * 100:>6.1f}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the measurement on the experiment's split; returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="configs/experiment/quickstart.yaml")
    ap.add_argument("--split", default="val")
    ap.add_argument("--sequences", type=int, default=6)
    ap.add_argument("--gaps", default="1,3,10,20,39")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args(argv)

    from tracking_zoo.config import build, compose, plugin_config

    cfg = compose(args.config, [f"splits=[{args.split}]", "tracker.name=gnn",
                                f"dataset.splits.{args.split}.sequences={args.sequences}"] + args.overrides)
    trk_cfg = plugin_config("tracker", cfg.tracker)[1]
    dataset = build("dataset", cfg.dataset)
    dataset.prepare(args.split)
    seqs = dataset.sequences(args.split)[: args.sequences]
    dets = detections_for(cfg, dataset, args.split, seqs)
    gaps = [int(g) for g in args.gaps.split(",")]
    right: dict[int, list[float]] = {g: [] for g in gaps}
    moved: dict[int, list[float]] = {g: [] for g in gaps}
    for seq in seqs:
        r, m = gap_matches(seq, dets[seq.name], trk_cfg, gaps)
        for g in gaps:
            right[g] += r[g]
            moved[g] += m[g]
    print(f"{args.split}, {len(seqs)} sequences, overrides: {' '.join(args.overrides) or '-'}")
    print(table(right, moved))
    return 0


if __name__ == "__main__":
    sys.exit(main())
