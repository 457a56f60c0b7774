"""What a run's errors consist of, from its ``per_output.csv`` (``eval.per_output=true``).

:func:`error_breakdown` takes the rows of one split and returns plain figures:
how many outputs fall outside the 3 cm / 30 deg gate, how much of the mean
rotation error the outputs 30 deg or more off make up, how often an output
outside the gate follows one outside the gate (persistence, frame to frame),
how well the tracker's own scores separate outputs inside the gate from those
outside (AUC), and, to first order, what withholding the lowest-scored outputs
would do to MGTA. Ground truth is read here, after the run; trackers never see it.

Errors are pooled over target-frames (the summary's ``rot_err_deg`` is a mean
of per-sequence means, so the two differ a little).
"""

from __future__ import annotations

import csv
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

import numpy as np

from ..conventions import SAME_GRASP_ANGLE
from ..errors import InputError

# at least the gate's angle off (30 deg; rounded: the radian constant gives 29.999...) counts as a gross failure
GROSS_DEG = round(float(np.degrees(SAME_GRASP_ANGLE)), 6)


def read_per_output(path: Path) -> list[dict]:
    """Rows of a ``per_output.csv`` (a run folder or the file itself) with typed values."""
    path = Path(path)
    if path.is_dir():
        path = path / "per_output.csv"
    if not path.is_file():
        raise InputError(f"{path}: no per_output.csv (run the experiment with eval.per_output=true)")
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        need = {"split", "sequence", "frame", "target", "present", "output", "score", "rot_err_deg", "within_gate",
                "matched_to"}
        missing = need - set(reader.fieldnames or [])
        if missing:
            raise InputError(f"{path}: not a per_output.csv (missing columns {', '.join(sorted(missing))})")
        rows = []
        for i, r in enumerate(reader, start=2):
            try:
                rows.append({
                    "split": r["split"], "sequence": r["sequence"], "frame": int(r["frame"]), "target": int(r["target"]),
                    "present": r["present"] == "True", "output": r["output"] == "True",
                    "score": _float(r["score"]), "rot_err_deg": _float(r["rot_err_deg"]),
                    "within_gate": r["within_gate"] == "True", "matched_to": int(r["matched_to"]),
                })
            except (TypeError, ValueError) as e:
                raise InputError(f"{path}, line {i}: unreadable row ({e})") from None
    return rows


def _float(text: str) -> float:
    return float(text) if text not in ("", "None") else float("nan")


def auc(positive: np.ndarray, negative: np.ndarray) -> float:
    """Probability that a positive's value exceeds a negative's (ties count half); NaN if either is empty."""
    from scipy.stats import mannwhitneyu

    positive, negative = np.asarray(positive, float), np.asarray(negative, float)
    if len(positive) == 0 or len(negative) == 0:
        return float("nan")
    return float(mannwhitneyu(positive, negative).statistic / (len(positive) * len(negative)))


def error_breakdown(rows: Iterable[Mapping], quantiles: Sequence[float] = (0.1, 0.2, 0.3)) -> dict:
    """Figures of one split's target-frames (rows as :func:`read_per_output` gives them).

    Returns a dict: ``num_gt`` (present target-frames), ``outputs`` (outputs of present targets),
    ``outside_gate`` (share of those outputs), ``gross`` (share 30 deg or more off),
    ``gross_mean_deg``, ``gross_share_of_rot_err`` (their part of the pooled mean),
    ``rot_err_deg`` (pooled mean), ``median_rot_err_inside_deg``, ``persistence`` (share of
    outputs outside the gate whose target's output in the previous frame was outside too, of
    those with one), ``score_auc`` (inside against outside), and ``withhold``: per quantile q,
    the outputs scored below the q-quantile, how many were matched (TP) and unmatched (FP),
    and the first-order MGTA change (FP - TP) / num_gt (later matches are assumed unchanged).
    """
    rows = list(rows)
    present = [r for r in rows if r["present"]]
    outs = [r for r in present if r["output"]]
    num_gt = len(present)
    res: dict = {"num_gt": num_gt, "outputs": len(outs)}
    if not outs:
        return res
    rot = np.array([r["rot_err_deg"] for r in outs])
    inside = np.array([r["within_gate"] for r in outs])
    gross = rot >= GROSS_DEG
    res.update(
        outside_gate=float((~inside).mean()), gross=float(gross.mean()),
        gross_mean_deg=float(rot[gross].mean()) if gross.any() else float("nan"),
        gross_share_of_rot_err=float(rot[gross].sum() / rot.sum()) if rot.sum() > 0 else float("nan"),
        rot_err_deg=float(rot.mean()),
        median_rot_err_inside_deg=float(np.median(rot[inside])) if inside.any() else float("nan"),
    )
    state = {(r["sequence"], r["target"], r["frame"]): r["within_gate"] for r in outs}
    prev = [state.get((r["sequence"], r["target"], r["frame"] - 1)) for r in outs if not r["within_gate"]]
    prev = [p for p in prev if p is not None]
    res["persistence"] = float(np.mean([not p for p in prev])) if prev else float("nan")
    score = np.array([r["score"] for r in outs])
    res["score_auc"] = auc(score[inside], score[~inside])
    matched = np.array([r["matched_to"] >= 0 for r in outs])
    res["withhold"] = []
    for q in quantiles:
        held = score < np.quantile(score, q)
        tp, fp = int((held & matched).sum()), int((held & ~matched).sum())
        res["withhold"].append({"quantile": q, "threshold": float(np.quantile(score, q)), "tp": tp, "fp": fp,
                                "mgta_change": (fp - tp) / num_gt})
    return res


__all__ = ["GROSS_DEG", "auc", "error_breakdown", "read_per_output"]
