"""A recorded sequence folder and the target selection of ``tz track``."""

from __future__ import annotations

import numpy as np
import pytest

from tracking_zoo.errors import DataError, InputError
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.live.sequence import parse_rows, read_frames, read_targets


def _cloud(seed):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-0.2, 0.2, (400, 3)) + [0, 0, 0.8]).astype(np.float32)


@pytest.mark.parametrize("spec, rows", [("0,3,5", [0, 3, 5]), ("0:4", [0, 1, 2, 3]), ("1:3,7", [1, 2, 7]), ("8:", [8, 9])])
def test_row_selections(spec, rows):
    assert parse_rows(spec, 10, "t").tolist() == rows


@pytest.mark.parametrize("spec, message", [("12", "row 12 out of range"), ("a,b", "bad row selection"), ("5:5", "selects no grasp"),
                                          ("1,1", "names a row twice")])
def test_bad_row_selections(spec, message):
    with pytest.raises(InputError, match=message):
        parse_rows(spec, 10, "t")


def test_targets_keep_their_row_numbers_as_track_ids(tmp_path):
    g = GraspGroup.from_parts(np.repeat(np.eye(3)[None], 6, 0), np.arange(18).reshape(6, 3) * 0.01, scores=np.arange(6.0))
    g.save_npy(tmp_path / "grasps.npy")
    t = read_targets(f"{tmp_path / 'grasps.npy'}:1,4")
    assert t.track_ids.tolist() == [1, 4]
    np.testing.assert_array_equal(t.array, g.array[[1, 4]])
    assert read_targets(str(tmp_path / "grasps.npy")).track_ids.tolist() == list(range(6))
    assert read_targets(f"{tmp_path / 'grasps.npy'}:2:5").track_ids.tolist() == [2, 3, 4]
    assert read_targets(f"{tmp_path / 'grasps.npy'}:0:2,5").track_ids.tolist() == [0, 1, 5]
    with pytest.raises(DataError, match="no such grasp file"):
        read_targets(str(tmp_path / "none.npy:0"))


def test_frames_in_name_order_with_timestamps_and_poses(tmp_path):
    for j in (10, 2, 1):  # written out of order
        np.save(tmp_path / f"frame_{j:04d}.npy", _cloud(j))
    (tmp_path / "timestamps.txt").write_text("# seconds\n0.5\n0.6\n\n0.75\n")
    poses = np.repeat(np.eye(4)[None], 3, 0)
    poses[:, 2, 3] = [0.5, 0.6, 0.7]
    np.save(tmp_path / "camera_poses.npy", poses)
    frames = list(read_frames(tmp_path))
    assert [p.name for p, _ in frames] == ["frame_0001.npy", "frame_0002.npy", "frame_0010.npy"]
    assert [f.index for _, f in frames] == [0, 1, 2]
    assert [f.timestamp for _, f in frames] == [0.5, 0.6, 0.75]
    assert [f.camera_pose[2, 3] for _, f in frames] == [0.5, 0.6, 0.7]
    np.testing.assert_array_equal(frames[2][1].points, _cloud(10))


def test_frames_without_poses_share_the_first_frames_fitted_pose(tmp_path):
    for j in range(2):
        np.save(tmp_path / f"f{j}.npy", _cloud(j))
    (f0, a), (f1, b) = read_frames(tmp_path)
    np.testing.assert_array_equal(a.camera_pose, b.camera_pose)
    assert (a.timestamp, b.timestamp) == (0.0, 1.0)


@pytest.mark.parametrize("stamps, message", [("0\n1\n", "2 timestamps for 3 cloud files"), ("0\n2\n1\n", "increase"),
                                             ("0\nx\n1\n", "not a number")])
def test_bad_timestamps(tmp_path, stamps, message):
    for j in range(3):
        np.save(tmp_path / f"f{j}.npy", _cloud(j))
    (tmp_path / "timestamps.txt").write_text(stamps)
    with pytest.raises(DataError, match=message):
        list(read_frames(tmp_path))


def test_bad_folders(tmp_path):
    with pytest.raises(DataError, match="no such sequence folder"):
        list(read_frames(tmp_path / "nope"))
    (tmp_path / "notes.txt").write_text("x")
    with pytest.raises(DataError, match="no cloud files"):
        list(read_frames(tmp_path))
    np.save(tmp_path / "f0.npy", _cloud(0))
    np.save(tmp_path / "camera_poses.npy", np.eye(4)[None].repeat(2, 0))
    with pytest.raises(DataError, match=r"expected shape \(1, 4, 4\)"):
        list(read_frames(tmp_path))


@pytest.mark.parametrize("spec", ["8:12", "12:", "-2:4"])
def test_a_range_past_the_end_is_refused_like_a_row(spec):
    with pytest.raises(InputError, match="out of range"):
        parse_rows(spec, 10, "t")
