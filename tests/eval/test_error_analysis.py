"""The error breakdown of per_output.csv rows, on hand-made rows."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from tracking_zoo.errors import InputError
from tracking_zoo.eval.error_analysis import auc, error_breakdown, read_per_output
from tracking_zoo.eval.runner import TARGET_FRAME_COLUMNS


def _row(frame, target, rot, inside, score, matched=None, present=True, output=True):
    return {"split": "s", "sequence": "q", "frame": frame, "target": target, "present": present, "output": output,
            "score": score, "rot_err_deg": rot, "within_gate": inside,
            "matched_to": (target if inside else -1) if matched is None else matched}


def test_breakdown_of_hand_made_rows():
    rows = [
        _row(1, 0, 2.0, True, 0.9), _row(2, 0, 4.0, True, 0.8),     # target 0: right twice
        _row(1, 1, 60.0, False, 0.3), _row(2, 1, 90.0, False, 0.2),  # target 1: gross twice (persistent)
        _row(1, 2, np.nan, False, np.nan, output=False),             # target 2: lost
        _row(2, 2, 20.0, False, 0.5),                                # ... then 20 deg off (outside the gate by distance)
        _row(2, 3, np.nan, False, 0.1, present=False),               # don't-care: not counted
    ]
    b = error_breakdown(rows, quantiles=(0.5,))
    assert b["num_gt"] == 6 and b["outputs"] == 5
    assert b["outside_gate"] == pytest.approx(3 / 5)
    assert b["gross"] == pytest.approx(2 / 5) and b["gross_mean_deg"] == pytest.approx(75.0)
    assert b["gross_share_of_rot_err"] == pytest.approx(150 / 176)
    assert b["rot_err_deg"] == pytest.approx(176 / 5)
    assert b["median_rot_err_inside_deg"] == pytest.approx(3.0)
    assert b["persistence"] == pytest.approx(1.0)  # target 1's frame 2 follows an outside output; target 2's has none
    assert b["score_auc"] == pytest.approx(1.0)  # every inside output outscores every outside one
    (w,) = b["withhold"]
    # scores below the median (0.5): 0.3 and 0.2, both unmatched: +2 / 6
    assert (w["tp"], w["fp"]) == (0, 2) and w["mgta_change"] == pytest.approx(2 / 6)


def test_auc_ties_and_empty():
    assert auc([1.0, 1.0], [1.0]) == pytest.approx(0.5)
    assert auc([0.0], [1.0]) == pytest.approx(0.0)
    assert np.isnan(auc([], [1.0]))


def test_read_per_output_round_trip_and_errors(tmp_path):
    path = tmp_path / "per_output.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, TARGET_FRAME_COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerow({"split": "val", "sequence": "v0", "frame": 1, "target": 0, "present": True, "output": True,
                    "score": 0.5, "trans_err_cm": 1.0, "rot_err_deg": 3.0, "within_gate": True, "matched_to": 0,
                    "on_object": 1})
        w.writerow({"split": "val", "sequence": "v0", "frame": 1, "target": 1, "present": True, "output": False,
                    "score": None, "trans_err_cm": None, "rot_err_deg": None, "within_gate": False, "matched_to": -1,
                    "on_object": -1})
    rows = read_per_output(tmp_path)  # the run folder
    assert rows[0]["present"] and rows[0]["within_gate"] and rows[0]["rot_err_deg"] == 3.0
    assert not rows[1]["output"] and np.isnan(rows[1]["score"])
    with pytest.raises(InputError, match="eval.per_output=true"):
        read_per_output(tmp_path / "elsewhere")
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="missing columns"):
        read_per_output(tmp_path / "bad.csv")
    path.write_text(path.read_text().replace("v0,1,0", "v0,one,0"))
    with pytest.raises(InputError, match="line 2"):
        read_per_output(path)
