"""tz bench on a few frames of the fake dataset, and the soak (slow) through real detector + trackers."""

from __future__ import annotations

import json

import pytest

from tracking_zoo.cli import main
from tracking_zoo.eval.bench import BASELINE, run_bench
from tracking_zoo.eval.soak import ping_pong, run_soak

def _experiment(frames: int, detector: str, num_grasps: int, tracker: str) -> str:
    """An experiment on one sequence of the fake dataset."""
    return (f"{{experiment: bench_test, mode: tracking, splits: [test], "
            f"dataset: {{name: fake_synth, sequences: 1, frames: {frames}}}, "
            f"detector: {{name: {detector}, num_grasps: {num_grasps}}}, tracker: {{name: {tracker}}}}}\n")


@pytest.fixture
def experiment(tmp_path, synth_plugins, fake_plugins, data_root):
    path = tmp_path / "bench.yaml"
    path.write_text(_experiment(4, "fake_oracle", 16, "nearest"))
    return path


def test_bench_rows_cover_every_m_and_thread_count_with_nearest_as_baseline(experiment):
    rows = run_bench(str(experiment), ["detector.name=fake_oracle", "tracker.name=fake_hold"], [8, 16], [1, 2],
                     frames=4, log=lambda _: None)
    assert {(r.num_grasps, r.threads, r.tracker) for r in rows} == {
        (m, n, t) for m in (8, 16) for n in (1, 2) for t in (BASELINE, "fake_hold")
    }
    for r in rows:
        assert r.frames == 4 and r.detector == "fake_oracle"
        assert r.cloud == "benchmark" and r.device == "cpu" and r.points > 0
        stages = (r.data_ms, r.detect_ms, r.track_ms, r.evaluate_ms)
        assert all(ms >= 0 for ms in stages)
        assert r.loop_fps == pytest.approx(1000.0 / sum(stages))
        if r.tracker == BASELINE:
            assert r.fps_vs_nearest == 1.0
    for m in (8, 16):
        for n in (1, 2):
            base = next(r for r in rows if (r.num_grasps, r.threads, r.tracker) == (m, n, BASELINE))
            hold = next(r for r in rows if (r.num_grasps, r.threads, r.tracker) == (m, n, "fake_hold"))
            assert hold.fps_vs_nearest == pytest.approx(hold.loop_fps / base.loop_fps)
            assert hold.detect_ms == base.detect_ms  # one set of detections per (detector, M, threads)


def test_tz_bench_command_prints_the_table_and_writes_json(experiment, tmp_path, capsys):
    out = tmp_path / "bench.json"
    status = main(["bench", "--config", str(experiment), "--frames", "3", "--ms", "8", "--threads", "1",
                   "--json", str(out), "detector.name=fake_oracle", "tracker.name=fake_hold"])
    assert status == 0
    printed = capsys.readouterr().out
    assert "| fake_oracle | fake_hold | 8 | 1 |" in printed and "| fake_oracle | nearest | 8 | 1 |" in printed
    rows = json.loads(out.read_text())
    assert [r["tracker"] for r in rows] == [BASELINE, "fake_hold"]


def test_an_unnamed_detector_set_leaves_out_those_that_read_ground_truth():
    from tracking_zoo.eval.bench import plugin_names

    names = plugin_names(None, [], "detector")
    assert "antipodal" in names and "oracle" not in names  # the oracle detects from ground truth
    assert plugin_names(None, ["detector.name=oracle"], "detector") == ["oracle"]  # named: as asked


def test_the_full_resolution_cloud_needs_a_dataset_with_its_options(experiment):
    from tracking_zoo.errors import ConfigError

    with pytest.raises(ConfigError, match="full-resolution"):
        run_bench(str(experiment), ["detector.name=fake_oracle", "tracker.name=fake_hold"], [8], [1], frames=3,
                  log=lambda _: None, clouds=("full",))


def test_full_resolution_overrides_give_moving_synth_a_640_x_480_uncropped_cloud():
    from tracking_zoo.config import compose
    from tracking_zoo.eval.bench import full_resolution

    over = full_resolution("configs/experiment/quickstart.yaml", [])
    ds = compose("configs/experiment/quickstart.yaml", over).dataset
    assert (ds.width, ds.height) == (640, 480) and ds.num_points == 640 * 480


def test_tz_bench_refuses_bad_options(experiment):
    assert main(["bench", "--config", str(experiment), "--frames", "1"]) != 0
    assert main(["bench", "--config", str(experiment), "--split", "nope", "detector.name=fake_oracle",
                 "tracker.name=fake_hold", "--ms", "8", "--threads", "1"]) != 0


def test_ping_pong_keeps_the_motion_continuous():
    it = ping_pong(4)
    order = [next(it) for _ in range(10)]
    assert order == [0, 1, 2, 3, 2, 1, 0, 1, 2, 3]


@pytest.mark.slow
@pytest.mark.timeout(1500)
def test_soak_memory_and_time_per_frame_stay_flat(tmp_path, synth_plugins, data_root):
    path = tmp_path / "soak.yaml"
    path.write_text(_experiment(8, "antipodal", 256, "gnn"))
    results = run_soak(str(path), [], count=160, every=32, log=lambda _: None)
    assert [r.tracker for r in results] == ["gnn", "pose6d"]
    for r in results:
        assert len(r.samples) == 5 and r.samples[-1].frame == 160
        assert r.rss_growth_mb() <= 50.0, f"{r.tracker}: RSS grew {r.rss_growth_mb():.0f} MB after warm-up"
        assert r.cpu_growth() <= 1.5, f"{r.tracker}: CPU time per frame grew by {r.cpu_growth():.2f}x"
