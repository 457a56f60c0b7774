"""Where the gnn tracker's outputs go on scenes of identical objects: its own object, the same grasp
on a copy, or elsewhere, and whether a right detection was there to pick.

    python research/scripts/gnn_twins.py [--config configs/experiment/table1_gnn_contact_graspnet.yaml]
                                   [--split identical] [--sequences N] [--out twins.json] [key=value ...]

The overrides go to the experiment (for instance ``tracker.pipeline=pick tracker.pick.match_to=follow
tracker.pick.lost_threshold=-1e9`` for the pipeline where the network decides every output, and
``tracker.global_features=false`` for its ablation). For every present target-frame with an output,
the output is counted as

- ``own``: the object under it (``tracking_zoo.eval.metrics.object_under``, as object switches are
  counted) is the target's;
- ``twin``: it is on another object and inside the gate (3 cm / 30 deg) of the *twin*, the target's
  grasp carried onto that object by the two objects' poses (the same grasp on a copy);
- ``elsewhere``: on another object, not its twin; ``none``: no object under it.

For the outputs not on the target's own object it also counts the frames where one of the frame's
detections lay inside the gate of the target's truth (a right pick was there) and where at least one
detection lay on the target's object. Ground truth is read here only, to score.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from tracking_zoo.eval.metrics import any_admissible, object_under
from tracking_zoo.geometry import invert_pose

KINDS = ("own", "twin", "elsewhere", "none")


def twin_sets(truth, j: int, k: int, steps: int) -> dict[int, np.ndarray]:
    """{object id: the target k's grasp carried onto that object (S, 4, 4), over its symmetry} for each
    other object of frame j with the same name as the target's (a copy), in frame j's camera."""
    first, now = truth.frames[0], truth.frames[j]
    own = int(first.targets.object_ids[k])
    g1 = invert_pose(first.pose_of(own)) @ first.targets.poses[k]  # the grasp in its object's frame
    name = truth.objects[own].name if own in truth.objects else None
    out = {}
    for oid in now.object_ids:
        oid = int(oid)
        if oid == own or oid not in truth.objects or truth.objects[oid].name != name:
            continue
        sym = truth.objects[oid].symmetry.group(steps)
        out[oid] = now.pose_of(oid) @ sym @ g1
    return out


def count_sequence(seq, dets: list, tracker, steps: int) -> dict:
    """One sequence through ``tracker`` (reset / update): the counts of the module docstring."""
    truth = seq.truth()
    counts = {k: 0 for k in KINDS} | {"right_detection_there": 0, "detection_on_own_object": 0, "present": 0}
    for j, frame in enumerate(seq.frames()):
        d = dets[j]
        if j == 0:
            tracker.reset(frame, d, seq.references)
            continue
        out = tracker.update(frame, d)
        tf = truth.frames[j]
        present = np.asarray(tf.presence, bool)
        counts["present"] += int(present.sum())
        under = object_under(frame.points, tf.point_object_ids, out)
        det_under = None
        for i, k in enumerate(out.track_ids):
            k = int(k)
            if k >= len(present) or not present[k]:
                continue
            own = int(truth.frames[0].targets.object_ids[k])
            if under[i] == own:
                counts["own"] += 1
                continue
            if under[i] <= 0:
                counts["none"] += 1
            else:
                twin = twin_sets(truth, j, k, steps).get(int(under[i]))
                is_twin = twin is not None and any_admissible(twin, out.translations[i : i + 1],
                                                              out.rotation_matrices[i : i + 1])
                counts["twin" if is_twin else "elsewhere"] += 1
            if any_admissible(truth.target_poses(j, k, steps), d.grasps.translations, d.grasps.rotation_matrices):
                counts["right_detection_there"] += 1
            det_under = object_under(frame.points, tf.point_object_ids, d.grasps) if det_under is None else det_under
            if (det_under == own).any():
                counts["detection_on_own_object"] += 1
    return counts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="configs/experiment/table1_gnn_contact_graspnet.yaml")
    ap.add_argument("--split", default="identical")
    ap.add_argument("--sequences", type=int, default=None, help="the first N sequences (default: all)")
    ap.add_argument("--out", default=None, help="write the counts as JSON here")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    from gnn_ceilings import detections_for  # benchmarks/

    from tracking_zoo.config import build, compose
    from tracking_zoo.eval.settings import EvalConfig

    extra = [f"splits=[{args.split}]"] + ([f"dataset.splits.{args.split}.sequences={args.sequences}"]
                                          if args.sequences else [])
    cfg = compose(args.config, args.overrides + extra)
    steps = EvalConfig().revolution_steps
    dataset = build("dataset", cfg.dataset)
    dataset.prepare(args.split)
    seqs = dataset.sequences(args.split)[: args.sequences]
    dets = detections_for(cfg, dataset, args.split, seqs)
    total = {}
    for seq in seqs:
        c = count_sequence(seq, dets[seq.name], build("tracker", cfg.tracker), steps)
        total = {k: total.get(k, 0) + v for k, v in c.items()}
        print(f"{seq.name}: " + ", ".join(f"{k} {v}" for k, v in c.items()), flush=True)
    off = sum(total[k] for k in KINDS[1:])
    report = {"config": args.config, "split": args.split, "overrides": args.overrides, "sequences": len(seqs), **total,
              "share_off_own": off / max(1, off + total["own"]),
              "twin_share_of_off": total["twin"] / max(1, off),
              "right_detection_share_of_off": total["right_detection_there"] / max(1, off)}
    print(json.dumps(report))
    if args.out:
        Path(args.out).write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    sys.exit(main())
