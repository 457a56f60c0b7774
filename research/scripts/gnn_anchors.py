"""How far each target is from its anchor, the reference detection whose detector features it takes.

    python research/scripts/gnn_anchors.py [--config configs/experiment/table1_gnn_contact_graspnet.yaml]
                                     [--splits val seen ...] [--sequences N] [key=value ...]

With ``tracker.inputs.features=detector`` the gnn tracker represents a target by the detector's seed feature
of one reference-frame detection, its anchor (``tz_gnn.core.anchor_indices``: the nearest in the grasp
cost dt / 3 cm + dR / 30 deg). This prints, per split, the translation and (flip-aware) rotation
between each target and its anchor, against the anchor chosen by position alone, and the share of
targets whose anchor lies inside the 3 cm / 30 deg gate. It reads the reference frame's detections
(the detection cache of ``tz run``) and the dataset's reference grasps, no ground truth of later frames.
"""

from __future__ import annotations

import argparse

import numpy as np

from gnn_ceilings import detections_for


def anchor_distances(targets, grasps) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """{rule: (dt (K,) m, dR (K,) rad)} between each target and its anchor under each rule."""
    from tracking_zoo.geometry import pairwise_grasp_distance
    from tz_gnn.core import anchor_indices

    dt, dR = pairwise_grasp_distance(targets.translations, targets.rotation_matrices, grasps.translations,
                                     grasps.rotation_matrices)
    rows = np.arange(len(targets))
    out = {}
    for rule, idx in (("position only", dt.argmin(1)), ("grasp cost (the tracker's)", anchor_indices(targets, grasps))):
        out[rule] = (dt[rows, idx], dR[rows, idx])
    return out


def main() -> None:
    from tracking_zoo.config import build, compose
    from tracking_zoo.conventions import SAME_GRASP_ANGLE, SAME_GRASP_DIST

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="configs/experiment/table1_gnn_contact_graspnet.yaml")
    ap.add_argument("--splits", nargs="*", default=["val"])
    ap.add_argument("--sequences", type=int, default=4)
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    cfg = compose(args.config, [f"splits=[{','.join(args.splits)}]", *args.overrides])
    dataset = build("dataset", cfg.dataset)
    print("| split | anchor | targets | median cm | median deg | mean deg | inside the gate |")
    print("|---|---|---|---|---|---|---|")
    for split in args.splits:
        seqs = dataset.sequences(split)[: args.sequences]
        dets = detections_for(cfg, dataset, split, seqs)
        found: dict[str, list] = {}
        for seq in seqs:
            for rule, (dt, dR) in anchor_distances(seq.references, dets[seq.name][0].grasps).items():
                found.setdefault(rule, []).append(np.stack([dt, dR], 1))
        for rule, parts in found.items():
            dt, dR = np.concatenate(parts).T
            inside = float(np.mean((dt <= SAME_GRASP_DIST) & (dR <= SAME_GRASP_ANGLE)))
            print(f"| {split} ({len(seqs)} seq.) | {rule} | {len(dt)} | {100 * np.median(dt):.2f} | "
                  f"{np.rad2deg(np.median(dR)):.1f} | {np.rad2deg(dR.mean()):.1f} | {inside:.2f} |")


if __name__ == "__main__":
    main()
