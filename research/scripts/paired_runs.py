"""Per-sequence differences between two runs of the same sequences: paired, with a bootstrap of their mean.

    python research/scripts/paired_runs.py BASE/per_sequence.csv NEW/per_sequence.csv [--column mgta]

Each file is a run's ``per_sequence.csv`` (``tz run`` / ``tz sweep``); the sequences both hold are
paired by (split, sequence). Prints each difference (new - base), their mean with its 95% percentile
bootstrap interval (2000 draws) and on how many sequences the new run is higher.
"""

from __future__ import annotations

import argparse
import csv
import sys

import numpy as np

from tracking_zoo.eval.bootstrap import bootstrap_mean_ci


def read(path: str, column: str) -> dict[tuple[str, str], float]:
    """{(split, sequence): value of ``column``} of one per_sequence.csv."""
    with open(path, newline="") as f:
        return {(r["split"], r["sequence"]): float(r[column]) for r in csv.DictReader(f)}


def paired(base: dict, new: dict, samples: int = 2000) -> dict:
    """The differences (new - base) over the keys both hold, their mean, its interval and the wins."""
    keys = sorted(set(base) & set(new))
    d = np.array([new[k] - base[k] for k in keys])
    lo, hi = bootstrap_mean_ci(d, samples=samples)
    return {"keys": keys, "diff": d, "mean": float(d.mean()) if len(d) else float("nan"), "ci": (lo, hi),
            "higher": int((d > 0).sum()), "lower": int((d < 0).sum())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base")
    ap.add_argument("new")
    ap.add_argument("--column", default="mgta")
    args = ap.parse_args()
    p = paired(read(args.base, args.column), read(args.new, args.column))
    print(", ".join(f"{k[1]} {x:+.3f}" for k, x in zip(p["keys"], p["diff"])))
    print(f"mean {p['mean']:+.3f} [{p['ci'][0]:+.3f}, {p['ci'][1]:+.3f}] over {len(p['keys'])} sequences; "
          f"higher on {p['higher']}, lower on {p['lower']}")


if __name__ == "__main__":
    sys.exit(main())
