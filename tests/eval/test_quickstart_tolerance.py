"""The quickstart sweep's MGTA stays within the stated tolerance of the documented figures.

The reference figures and the tolerance live in docs/reliability.md (one home); this
test reruns ``tz sweep configs/sweep/quickstart.yaml`` (recording off, which changes
no figure) and compares. Slow: minutes on 2 cores with the data cached, more without.
"""

from __future__ import annotations

import csv
import re

import pytest

from tracking_zoo.eval.sweep import run_sweep
from tracking_zoo.paths import project_root

DOC = project_root() / "docs" / "reliability.md"


def documented() -> tuple[dict[str, float], float]:
    """({variant: MGTA}, tolerance) from docs/reliability.md's quickstart lines."""
    text = DOC.read_text()
    tol = float(re.search(r"quickstart MGTA tolerance: \+-([0-9.]+)", text).group(1))
    figures = {m.group(1): float(m.group(2)) for m in re.finditer(r"^\| (nearest|pose6d|gnn) \| ([0-9.]+) \|", text, re.M)}
    return figures, tol


def test_the_documented_figures_are_readable():
    figures, tol = documented()
    assert set(figures) == {"nearest", "pose6d", "gnn"} and 0 < tol < 0.1


@pytest.mark.slow
@pytest.mark.timeout(1800)
def test_quickstart_mgta_is_within_the_tolerance(tmp_path, monkeypatch):
    figures, tol = documented()
    monkeypatch.chdir(tmp_path)  # the sweep folder goes under ./runs
    folder = run_sweep(project_root() / "configs" / "sweep" / "quickstart.yaml", ["eval.record=false"])
    with open(folder / "table.csv") as fh:
        got = {row["variant"]: float(row["mgta"]) for row in csv.DictReader(fh)}
    for variant, want in figures.items():
        assert abs(got[variant] - want) <= tol, f"{variant}: MGTA {got[variant]:.4f}, documented {want:.4f} +- {tol}"
