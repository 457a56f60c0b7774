"""research/scripts/output_errors.py: the breakdown of a tiny run's per_output.csv, and a clear refusal."""

from __future__ import annotations

import pytest

import output_errors
from tracking_zoo.cli import main as tz


def test_it_breaks_down_a_runs_outputs(run_script, synth_experiment, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert tz(["--quiet", "run", str(synth_experiment), "eval.per_output=true", "eval.record=false"]) == 0
    run = capsys.readouterr().out.strip().splitlines()[-1]
    out = run_script(output_errors, tmp_path / run, "--quantiles", "0.5")
    lines = out.splitlines()
    assert lines[0].startswith("test: ") and " outputs for " in lines[0]
    assert any(line.strip().startswith("outside the gate: ") for line in lines)
    assert sum("withhold scores <" in line for line in lines) == 1


def test_a_folder_without_per_output_csv_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("sys.argv", ["output_errors.py", str(tmp_path)])
    assert output_errors.main() == 2
    assert capsys.readouterr().err.startswith("output_errors: ")
