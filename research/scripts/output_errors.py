"""What a run's errors consist of: gross failures, their persistence, and whether the scores tell.

    tz run configs/experiment/quickstart.yaml 'splits=[val]' eval.per_output=true [key=value ...]
    python research/scripts/output_errors.py runs/quickstart/<stamp> [--quantiles 0.1,0.2,0.3]

Reads the run folder's ``per_output.csv`` and prints, per split, the figures of
:func:`tracking_zoo.eval.error_analysis.error_breakdown`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="a run folder (or its per_output.csv)")
    ap.add_argument("--quantiles", default="0.1,0.2,0.3")
    args = ap.parse_args()

    from tracking_zoo.errors import TrackingZooError
    from tracking_zoo.eval.error_analysis import GROSS_DEG, error_breakdown, read_per_output

    try:
        rows = read_per_output(args.run)
        quantiles = [float(q) for q in args.quantiles.split(",")]
    except (TrackingZooError, ValueError) as e:
        print(f"output_errors: {e}", file=sys.stderr)
        return 2
    for split in dict.fromkeys(r["split"] for r in rows):
        b = error_breakdown([r for r in rows if r["split"] == split], quantiles)
        print(f"{split}: {b['outputs']} outputs for {b['num_gt']} present target-frames")
        if not b["outputs"]:
            continue
        print(f"  outside the gate: {b['outside_gate']:.3f}; >= {GROSS_DEG:.0f} deg off: {b['gross']:.3f} "
              f"(mean {b['gross_mean_deg']:.1f} deg, {b['gross_share_of_rot_err']:.2f} of the mean rot err "
              f"{b['rot_err_deg']:.2f} deg)")
        print(f"  median rot err inside the gate: {b['median_rot_err_inside_deg']:.2f} deg; outside after outside: "
              f"{b['persistence']:.3f}")
        print(f"  score AUC (inside vs outside): {b['score_auc']:.3f}")
        for w in b["withhold"]:
            print(f"  withhold scores < {w['threshold']:.4g} (q {w['quantile']:.2f}): {w['tp']} TP, {w['fp']} FP, "
                  f"MGTA {w['mgta_change']:+.4f} (first order)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
