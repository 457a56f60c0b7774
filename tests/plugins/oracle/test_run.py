"""The oracle end to end: ``tz run`` of the public-detections experiment on a tiny split."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from tracking_zoo.cli import main
from tracking_zoo.paths import project_root

EXPERIMENT = project_root() / "configs" / "experiment" / "table1_public.yaml"
SPLIT = "dataset.splits.quickstart"


@pytest.mark.slow
def test_tz_run_on_public_detections(tmp_path, monkeypatch, capsys):
    sys.path.insert(0, str(Path(__file__).parents[1] / "moving_synth"))
    from conftest import write_meshes  # the moving_synth tests' small meshes

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("TRACKING_ZOO_DATA", str(tmp_path / "data"))
    overrides = ["splits=[quickstart]", f"{SPLIT}.objects={write_meshes(tmp_path / 'meshes')}", f"{SPLIT}.sequences=1",
                 f"{SPLIT}.frames=4", "dataset.width=160", "dataset.height=90", "dataset.num_points=3000",
                 "dataset.annotation_points=40", "dataset.annotation_views=40", "detector.annotation_points=40",
                 "detector.annotation_views=40", "tracker.name=nearest", "eval.record=false", "eval.bootstrap_samples=50"]
    assert main(["-q", "run", str(EXPERIMENT), *overrides]) == 0
    run = Path(capsys.readouterr().out.strip().splitlines()[-1])
    summary = json.loads((run / "summary.json").read_text())
    assert summary["detector"] == {"name": "oracle", "num_grasps": 1024, "preset": "clean"}
    split = summary["splits"]["quickstart"]
    assert split["detector_recall"] >= 0.9
    assert split["mgta"] > 0.0 and "mgta_published" in split
