"""``tz track``: its files on a small folder of clouds, and the same tracked grasps as ``tz run``."""

from __future__ import annotations

import csv
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from fakes import FakeDetector, HoldTracker, make_plugin_module
from tracking_zoo.cli import main
from tracking_zoo.eval.recording import entity_paths
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.live.tracked import load_tracked
from tracking_zoo.paths import project_root

QUICKSTART = project_root() / "configs" / "experiment" / "quickstart.yaml"


def run_tz(capsys, *argv) -> tuple[int, str, str]:
    rc = main(["-q", *argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.fixture
def fakes(register_plugin):
    register_plugin(make_plugin_module("tests-track-fakes", register_detectors=[FakeDetector], register_trackers=[HoldTracker]))


def _folder(tmp_path, frames=3):
    seq = tmp_path / "seq"
    seq.mkdir()
    rng = np.random.default_rng(0)
    for j in range(frames):
        np.save(seq / f"{j:03d}.npy", (rng.uniform(-0.2, 0.2, (300, 3)) + [0, 0, 0.7]).astype(np.float32))
    (seq / "timestamps.txt").write_text("\n".join(str(0.1 * j) for j in range(frames)) + "\n")
    grasps = GraspGroup.from_parts(np.repeat(np.eye(3)[None], 5, 0), np.arange(15).reshape(5, 3) * 0.01 + [0, 0, 0.7],
                                   scores=np.linspace(1, 0.5, 5))
    grasps.save_npy(tmp_path / "grasps.npy")
    return seq, grasps


def test_files_of_a_track_folder(tmp_path, monkeypatch, capsys, fakes):
    monkeypatch.chdir(tmp_path)
    seq, grasps = _folder(tmp_path)
    rc, out, err = run_tz(capsys, "track", str(seq), "--targets", f"{tmp_path / 'grasps.npy'}:1,3",
                          "detector.name=fake_detector", "tracker.name=fake_hold")
    assert rc == 0, err
    folder = Path(out.strip().splitlines()[-1])
    assert folder.parent == tmp_path / "runs" / "track"
    with np.load(folder / "tracked.npz") as z:
        assert z["frame_file"].tolist() == ["000.npy", "001.npy", "002.npy"]
        np.testing.assert_allclose(z["frame_timestamp"], [0.0, 0.1, 0.2])
        assert z["target_track_id"].tolist() == [1, 3] and z["num_detections"].tolist() == [4, 4, 4]
        np.testing.assert_array_equal(z["latency_ms"], z["detector_ms"] + z["tracker_ms"])
    tracked = load_tracked(folder / "tracked.npz")
    for j in range(3):  # the hold tracker echoes its targets
        assert tracked[j].track_ids.tolist() == [1, 3]
        np.testing.assert_array_equal(tracked[j].array, grasps.array[[1, 3]])
    rows = list(csv.DictReader(open(folder / "latency.csv")))
    assert [r["file"] for r in rows] == ["000.npy", "001.npy", "002.npy"] and all(float(r["latency_ms"]) > 0 for r in rows)
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["frames"] == 3 and summary["target_rows"] == [1, 3] and summary["tracked_share"] == 1.0
    assert {"/live/cloud", "/live/targets", "/live/tracked", "/metrics/latency_ms"} <= set(entity_paths(folder / "recording.rrd"))


@pytest.mark.parametrize("targets, message", [("none.npy", "no such grasp file"), ("grasps.npy:7", "row 7 out of range"),
                                              ("grasps.npy:x", "bad row selection")])
def test_bad_targets_exit_2_without_a_folder(tmp_path, monkeypatch, capsys, fakes, targets, message):
    monkeypatch.chdir(tmp_path)
    seq, _ = _folder(tmp_path)
    rc, _, err = run_tz(capsys, "track", str(seq), "--targets", str(tmp_path / targets), "detector.name=fake_detector",
                        "tracker.name=fake_hold")
    assert rc == 2 and message in err and not (tmp_path / "runs").exists()


def test_bad_cloud_in_the_sequence_names_the_file(tmp_path, monkeypatch, capsys, fakes):
    monkeypatch.chdir(tmp_path)
    seq, _ = _folder(tmp_path)
    np.save(seq / "001.npy", np.zeros((10, 4)))
    rc, _, err = run_tz(capsys, "track", str(seq), "--targets", str(tmp_path / "grasps.npy"),
                        "detector.name=fake_detector", "tracker.name=fake_hold")
    assert rc == 2 and "001.npy" in err and "shape" in err


class SpoilingTracker(HoldTracker):
    """The hold tracker, which also overwrites the cloud file ``spoil`` with junk at frame ``at``
    (a file changed during a run, after the check before the first frame)."""

    name = "fake_spoiler"

    @dataclass
    class Config:
        spoil: str = ""
        at: int = 2

    def update(self, frame, detections):
        if frame.index == self.cfg.at:
            Path(self.cfg.spoil).write_bytes(b"junk")
        return self.targets


@pytest.fixture
def spoiler(register_plugin):
    register_plugin(make_plugin_module("tests-track-spoiler", register_detectors=[FakeDetector],
                                       register_trackers=[HoldTracker, SpoilingTracker]))


FAKES = ["detector.name=fake_detector", "tracker.name=fake_hold"]


def _with_bad_files(tmp_path):
    """A 6-frame folder whose frames 3 (a .ply open3d cannot parse) and 4 (no points) are bad."""
    seq, grasps = _folder(tmp_path, frames=6)
    (seq / "003.npy").unlink()
    (seq / "003.ply").write_text("not a ply header\n")
    np.save(seq / "004.npy", np.zeros((0, 3), np.float32))
    return seq


def test_every_file_is_checked_before_the_first_frame(tmp_path, monkeypatch, capfd, fakes):
    monkeypatch.chdir(tmp_path)
    seq = _with_bad_files(tmp_path)
    rc = main(["-q", "track", str(seq), "--targets", str(tmp_path / "grasps.npy"), *FAKES])
    out, err = capfd.readouterr()
    assert rc == 2 and "2 of 6 cloud files cannot be used" in err and "003.ply" in err and "004.npy" in err
    assert "--skip-bad-frames" in err and not (tmp_path / "runs").exists()
    # open3d's own messages reach the terminal only inside the one-paragraph error
    assert out == "" and [line.split(":")[0] for line in err.strip().splitlines()] == ["tz track"]


def test_skip_bad_frames_records_them(tmp_path, monkeypatch, capsys, fakes):
    monkeypatch.chdir(tmp_path)
    seq = _with_bad_files(tmp_path)
    rc, out, err = run_tz(capsys, "track", str(seq), "--targets", str(tmp_path / "grasps.npy"), *FAKES, "--skip-bad-frames")
    assert rc == 0, err
    folder = Path(out.strip().splitlines()[-1])
    with np.load(folder / "tracked.npz") as z:
        assert z["frame_index"].tolist() == [0, 1, 2, 5] and z["frame_file"].tolist() == ["000.npy", "001.npy", "002.npy", "005.npy"]
        assert z["skipped_index"].tolist() == [3, 4] and z["skipped_file"].tolist() == ["003.ply", "004.npy"]
        assert "no points" in z["skipped_reason"][0] and "empty" in z["skipped_reason"][1]
        np.testing.assert_allclose(z["frame_timestamp"], [0.0, 0.1, 0.2, 0.5])  # timestamps.txt still lines up
    assert sorted(load_tracked(folder / "tracked.npz")) == [0, 1, 2, 5]
    log = (folder / "log.txt").read_text()
    assert "skipped frame 3 (003.ply)" in log and "skipped frame 4 (004.npy)" in log
    assert json.loads((folder / "summary.json").read_text())["skipped"] == ["003.ply", "004.npy"]


def test_the_first_frame_cannot_be_skipped(tmp_path, monkeypatch, capsys, fakes):
    monkeypatch.chdir(tmp_path)
    seq, _ = _folder(tmp_path)
    np.save(seq / "000.npy", np.full((10, 3), np.nan))
    rc, _, err = run_tz(capsys, "track", str(seq), "--targets", str(tmp_path / "grasps.npy"), *FAKES, "--skip-bad-frames")
    assert rc == 2 and "first cloud file" in err and "000.npy" in err and not (tmp_path / "runs").exists()


@pytest.mark.parametrize("skip", [False, True])
def test_a_frame_spoilt_mid_run(tmp_path, monkeypatch, capsys, spoiler, skip):
    monkeypatch.chdir(tmp_path)
    seq, _ = _folder(tmp_path, frames=6)
    argv = ["track", str(seq), "--targets", str(tmp_path / "grasps.npy"), "detector.name=fake_detector",
            "tracker.name=fake_spoiler", f"tracker.spoil={seq / '003.npy'}"] + (["--skip-bad-frames"] if skip else [])
    rc, out, err = run_tz(capsys, *argv)
    folder = Path(out.strip().splitlines()[-1])  # printed last on stdout either way
    assert folder.parent == tmp_path / "runs" / "track"
    kept = [0, 1, 2, 4, 5] if skip else [0, 1, 2]
    with np.load(folder / "tracked.npz") as z:
        assert z["frame_index"].tolist() == kept
    assert [int(r["frame"]) for r in csv.DictReader(open(folder / "latency.csv"))] == kept
    log = (folder / "log.txt").read_text()
    if skip:
        assert rc == 0 and "skipped frame 3 (003.npy)" in log and (folder / "summary.json").is_file()
    else:
        assert rc == 2 and "003.npy" in err and str(folder) in err and "the 3 frames before it written" in err
        assert "stopped at frame file 3" in log and not (folder / "summary.json").exists()


def test_targets_take_one_file_and_refuse_a_range_past_the_end(tmp_path, monkeypatch, capsys, fakes):
    monkeypatch.chdir(tmp_path)
    seq, grasps = _folder(tmp_path)  # grasps.npy holds 5 rows
    rc, _, err = run_tz(capsys, "track", str(seq), "--targets", str(tmp_path / "grasps.npy"), str(tmp_path / "grasps.npy"), *FAKES)
    assert rc == 2 and "--targets takes one grasp file" in err
    rc, _, err = run_tz(capsys, "track", str(seq), "--targets", f"{tmp_path / 'grasps.npy'}:3:9", *FAKES)
    assert rc == 2 and "rows 3:9 out of range" in err and not (tmp_path / "runs").exists()  # was: cut to rows 3, 4


SPLIT = "dataset.splits.quickstart"
#: A one-sequence, 4-frame quickstart split on small meshes, with a moving camera.
TINY = [f"{SPLIT}.sequences=1", f"{SPLIT}.frames=4", "dataset.width=160", "dataset.height=90", "dataset.num_points=3000",
        "dataset.annotation_points=40", "dataset.annotation_views=40", "dataset.camera_motion_prob=1.0"]


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """(data root, overrides, folder of .npz clouds, references file) of the tiny split's sequence."""
    sys.path.insert(0, str(Path(__file__).parents[1] / "plugins" / "moving_synth"))
    from conftest import write_meshes  # the moving_synth tests' small meshes

    from tracking_zoo.config import build, compose
    from tracking_zoo.live import save_frame

    root = tmp_path_factory.mktemp("exported")
    overrides = [f"{SPLIT}.objects={write_meshes(root / 'meshes')}", *TINY]
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TRACKING_ZOO_DATA", str(root / "data"))
        seq = build("dataset", compose(QUICKSTART, overrides).dataset).sequences("quickstart")[0]
        clouds = root / "clouds"
        clouds.mkdir()
        poses = []
        for frame in seq.frames():
            save_frame(clouds / f"frame_{frame.index:04d}.npz", frame)
            poses.append(frame.camera_pose)
    assert not np.allclose(poses[0], poses[-1])  # the camera moves: the clouds must carry its poses
    seq.references.save_npy(root / "references.npy")
    return root / "data", overrides, clouds, root / "references.npy"


@pytest.mark.slow
@pytest.mark.parametrize("tracker", [["tracker.name=gnn"], ["tracker.name=nearest", "tracker.max_cost=100"]], ids=["gnn", "nearest"])
def test_same_tracked_grasps_as_tz_run(tmp_path, monkeypatch, capsys, exported, tracker):
    """A moving_synth sequence exported as .npz clouds: tz track with the quickstart's detector gives
    tz run's outputs bit for bit (nearest with a loose gate, so that it keeps its targets on these
    sparse clouds)."""
    data, overrides, clouds, references = exported
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("TRACKING_ZOO_DATA", str(data))
    rc, out, err = run_tz(capsys, "run", str(QUICKSTART), *overrides, *tracker, "eval.export=true",
                          "eval.detection_cache=false", "eval.bootstrap_samples=10")
    assert rc == 0, err
    run = Path(out.strip().splitlines()[-1])
    # the quickstart experiment keeps every detection (detector.min_score: 0); tz track gets the same detector
    rc, out, err = run_tz(capsys, "track", str(clouds), "--targets", str(references), *tracker, "detector.min_score=0")
    assert rc == 0, err
    track = Path(out.strip().splitlines()[-1])
    with np.load(run / "outputs.npz") as a, np.load(track / "tracked.npz") as b:
        assert len(b["frame_file"]) == 4 and len(a["output_frame"]) > len(b["target_track_id"])  # frames after 0 have outputs
        for key in ("output_frame", "output_track_id", "output_grasp"):
            np.testing.assert_array_equal(b[key], a[key], err_msg=key)
