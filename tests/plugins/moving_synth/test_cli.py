"""`tz data generate` on moving_synth: builds the split and prints its folder."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.mark.slow
def test_tz_data_generate(helpers, tmp_path, monkeypatch, capsys):
    from tracking_zoo.cli import main

    monkeypatch.setenv("TRACKING_ZOO_DATA", str(tmp_path / "data"))
    meshes = helpers.write_meshes(tmp_path / "meshes")
    args = ["data", "generate", "dataset:moving_synth", "splits=[quickstart]",
            f"dataset.splits.quickstart.objects={meshes}", "dataset.splits.quickstart.sequences=1",
            "dataset.splits.quickstart.frames=3", "dataset.splits.quickstart.min_objects=2",
            "dataset.width=160", "dataset.height=90", "dataset.num_points=2000",
            "dataset.annotation_points=40", "dataset.annotation_views=40"]
    assert main(args) == 0
    folder = Path(capsys.readouterr().out.strip().splitlines()[-1])
    assert folder.parent == tmp_path / "data" / "moving_synth" and folder.name.startswith("quickstart-")
    assert sorted(p.name for p in folder.iterdir()) == ["MANIFEST.json", "objects.npz", "seq_0000.npz"]
    # a second call finds the cached split
    assert main(args) == 0
    assert Path(capsys.readouterr().out.strip().splitlines()[-1]) == folder
