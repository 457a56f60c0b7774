"""research/scripts/paired_runs.py: per-sequence differences of two runs, paired by (split, sequence)."""

from __future__ import annotations

import csv

import pytest

import paired_runs


def _per_sequence(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["split", "sequence", "mgta"])
        w.writeheader()
        w.writerows({"split": s, "sequence": q, "mgta": m} for s, q, m in rows)
    return str(path)


def test_differences_are_paired_by_split_and_sequence_and_bootstrapped(tmp_path, capsys, monkeypatch):
    base = _per_sequence(tmp_path / "base.csv", [("seen", "a", 0.1), ("seen", "b", 0.5), ("seen", "c", 0.2),
                                                 ("novel", "a", 0.9)])
    new = _per_sequence(tmp_path / "new.csv", [("seen", "c", 0.5), ("seen", "a", 0.3), ("seen", "b", 0.4),
                                               ("similar", "x", 0.0)])
    p = paired_runs.paired(paired_runs.read(base, "mgta"), paired_runs.read(new, "mgta"), samples=500)
    # Only the sequences both runs hold count, whatever their order in the files.
    assert p["keys"] == [("seen", "a"), ("seen", "b"), ("seen", "c")]
    assert p["diff"] == pytest.approx([0.2, -0.1, 0.3])
    assert p["mean"] == pytest.approx(0.4 / 3) and (p["higher"], p["lower"]) == (2, 1)
    lo, hi = p["ci"]
    assert -0.1 <= lo < p["mean"] < hi <= 0.3
    monkeypatch.setattr("sys.argv", ["paired_runs.py", base, new])
    paired_runs.main()
    out = capsys.readouterr().out
    assert "a +0.200, b -0.100, c +0.300" in out and "over 3 sequences; higher on 2, lower on 1" in out
