"""tz plot: stress curves, break points and bars from a sweep folder's table.csv."""

from __future__ import annotations

import csv
import json

import pytest
import yaml

from tracking_zoo.cli import main
from tracking_zoo.eval.table import TRACKING_COLUMNS

STRESS_MGTA = {"nearest": [0.4, 0.3, 0.1, 0.0], "gnn": [0.8, 0.7, 0.5, 0.3]}
SPEEDS = {"stress_base": 1.0, "speed_x2": 2.0, "speed_x3": 3.0, "speed_x4": 4.0}


def _sweep(folder, mgta: dict, settings: dict, published: bool = False):
    """A sweep folder as tz sweep writes it: table.csv and per variant config.yaml (+ summary.json)."""
    folder.mkdir(parents=True)
    rows = []
    for variant, values in mgta.items():
        (folder / variant).mkdir()
        cfg = {"dataset": {"name": "moving_synth", "fps": 10.0, "splits": settings}}
        (folder / variant / "config.yaml").write_text(yaml.safe_dump(cfg))
        splits = {}
        for split, m in zip(settings, values):
            rows.append({"variant": variant, "split": split, "mgta": m, "mgta_ci95_lo": m - 0.1, "mgta_ci95_hi": m + 0.1,
                         "trans_err_cm": 1 + m, "rot_err_deg": 10 * m})
            splits[split] = {"mgta": m, "mgta_ci95": [m - 0.1, m + 0.1]}
            if published:
                splits[split] |= {"mgta_published": m + 0.3, "mgta_published_ci95": [m + 0.2, m + 0.4]}
        (folder / variant / "summary.json").write_text(json.dumps({"splits": splits}))
    with open(folder / "table.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=TRACKING_COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return folder


def _speed_settings():
    return {s: {"objects": "seen", "speed_scale": v} for s, v in SPEEDS.items()}


def test_stress_sweep_gives_curves_and_break_points(tmp_path, capsys):
    folder = _sweep(tmp_path / "stress_speed" / "stamp", STRESS_MGTA, _speed_settings())
    assert main(["plot", str(folder)]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert out[-1] == str(folder)
    assert "| nearest | 0.40 | 3 |" in out and "| gnn | 0.80 | 4 |" in out  # the break points, as Markdown
    for name in ("mgta.png", "mgta.svg", "errors.png", "errors.svg"):
        assert (folder / name).stat().st_size > 1000
    assert (folder / "mgta.png").read_bytes()[:4] == b"\x89PNG"
    points = {r["variant"]: r for r in csv.DictReader(open(folder / "breakpoints.csv"))}
    assert float(points["nearest"]["below_half_at"]) == 3.0  # 0.1 < 0.4 / 2 first at x3
    assert float(points["gnn"]["below_half_at"]) == 4.0  # 0.5 is not below 0.4; 0.3 is
    assert float(points["gnn"]["base_mgta"]) == 0.8


def test_axis_read_from_a_variant_run_in_parts(tmp_path):
    from tracking_zoo.eval.plots import read_table, stress_axis

    folder = _sweep(tmp_path / "parts", STRESS_MGTA, _speed_settings())
    for variant in STRESS_MGTA:
        part = folder / variant / "parts" / "speed_x2-seed0"
        part.mkdir(parents=True)
        (folder / variant / "config.yaml").rename(part / "config.yaml")
    axis = stress_axis(folder, read_table(folder))
    assert axis.key == "speed_scale" and axis.x["speed_x4"] == 4.0


def test_rate_axis_is_time_between_frames(tmp_path):
    from tracking_zoo.eval.plots import read_table, stress_axis

    settings = {"stress_base": {"fps": 0.0}, "dt_200ms": {"fps": 5.0}, "dt_400ms": {"fps": 2.5}}
    folder = _sweep(tmp_path / "rate", {"gnn": [0.8, 0.6, 0.2]}, settings)
    axis = stress_axis(folder, read_table(folder))
    assert axis.key == "fps" and axis.base == "stress_base"
    assert axis.x == pytest.approx({"stress_base": 100.0, "dt_200ms": 200.0, "dt_400ms": 400.0})


def test_other_sweep_gives_bars_and_both_protocols(tmp_path, capsys):
    settings = {"seen": {"objects": "seen"}, "novel": {"objects": "novel"}}
    folder = _sweep(tmp_path / "table1" / "stamp", {"nearest": [0.1, 0.0], "gnn": [0.5, 0.4]}, settings, published=True)
    assert main(["plot", str(folder)]) == 0
    assert (folder / "mgta.svg").is_file() and (folder / "protocols.png").is_file()
    assert not (folder / "breakpoints.csv").exists()


def test_not_a_sweep_folder_is_a_clear_error(tmp_path, capsys):
    assert main(["plot", str(tmp_path)]) != 0
    assert "table.csv" in capsys.readouterr().err
