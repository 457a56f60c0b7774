from dataclasses import asdict

import numpy as np
import torch
import pytest

from tracking_zoo.grasps import GraspGroup
from tracking_zoo.paths import project_root
from tz_gnn import GnnTracker, TrackerConfig
from tz_gnn.checkpoint import save_checkpoint
from tz_gnn.model import GnnNet

from .conftest import as_frames


def _targets(det, n=5):
    return det.grasps[np.arange(n)].with_columns(track_ids=np.arange(10, 10 + n))


def _tiny_tracker(tmp_path, tiny, **kw):
    net = GnnNet(tiny)
    path = tmp_path / "gnn.pt"
    save_checkpoint(path, {"state_dict": net.state_dict(), "arch": asdict(tiny)}, {"lost_threshold": -5.0})
    return GnnTracker(TrackerConfig(checkpoint=str(path), model=tiny, num_threads=1, **kw))


def test_tracks_every_target_with_its_id_and_keeps_memory_bounded(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, memory_size=4)
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    for _ in range(3):  # 9 updates: more than the pool holds
        for f, d in zip(frames[1:], dets[1:]):
            out = trk.update(f, d)
            assert isinstance(out, GraspGroup)
            assert sorted(out.track_ids.tolist()) == list(range(10, 15))
    assert all(len(p) <= 4 for p in trk._rt.pools) and all(len(p) >= 2 for p in trk._rt.pools)


def test_lost_below_threshold_then_reacquired(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, lost_threshold=1e6)  # no score reaches this
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    assert len(trk.update(frames[1], dets[1])) == 0
    assert all(len(p) == 0 for p in trk._rt.pools)  # nothing remembered while lost
    trk._rt.threshold = -5.0  # the target "scores high enough" again
    assert len(trk.update(frames[2], dets[2])) == 5


def test_correspondence_only_returns_detections(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, refine=False, global_features=False)
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    out = trk.update(frames[1], dets[1])
    det_t = dets[1].grasps.translations
    assert len(out) == 5
    assert all(np.min(np.linalg.norm(det_t - t, axis=1)) < 1e-9 for t in out.translations)


def test_shipped_checkpoint_loads_and_runs(window):
    cfg = TrackerConfig(num_threads=1)
    if not (project_root() / cfg.checkpoint).is_file():
        pytest.fail(f"no shipped checkpoint at {cfg.checkpoint}")
    trk = GnnTracker(cfg)
    assert trk._rt.manifest["steps"] > 0
    frames, dets = as_frames(window)
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    outs = [trk.update(f, d) for f, d in zip(frames[1:], dets[1:])]
    assert all(set(o.track_ids.tolist()) <= set(range(10, 15)) for o in outs)
    for o in outs:
        R = o.rotation_matrices
        assert np.allclose(np.einsum("nji,njk->nik", R, R), np.eye(3), atol=1e-6)


def test_max_jump_gate_loses_then_reacquires_without_gate(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, max_jump=1e-6)  # no detection of frame 1 sits on a target's frame-0 centre
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    assert len(trk.update(frames[1], dets[1])) == 0
    assert len(trk.update(frames[2], dets[2])) == 5  # after a lost frame the gate is open


def test_match_to_previous_uses_the_last_picks_and_falls_back_to_the_reference(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, match_to="previous", refine=False)
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    rt = trk._rt
    assert rt._query() is rt.ref  # nothing tracked yet: the reference side
    trk.update(frames[1], dets[1])
    q = rt._query()
    assert q.shape[2] == rt.ref.shape[2] and not torch.equal(q[0, :5], rt.ref[0, :5])
    rt.prev_feats[0] = None  # a lost target is looked for by its reference features
    assert torch.equal(rt._query()[0, 0], rt.ref[0, 0])
    assert len(trk.update(frames[2], dets[2])) == 5


def test_bad_match_to_is_a_config_error(tmp_path, tiny):
    from tracking_zoo.errors import ConfigError

    with pytest.raises(ConfigError, match="match_to"):
        _tiny_tracker(tmp_path, tiny, match_to="nearest")


def test_a_moved_camera_is_brought_back_to_the_reference_camera(tmp_path, tiny, window):
    from scipy.spatial.transform import Rotation

    from tracking_zoo import Frame
    from tracking_zoo.geometry import make_pose

    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny)
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    rt = trk._rt
    f = frames[1]
    assert rt._to_reference_camera(f) is None  # same camera as the reference frame
    # the same observation from a camera moved by D (points and grasps re-expressed in it)
    D = make_pose(Rotation.from_euler("xyz", [0.1, -0.2, 0.3]).as_matrix(), [0.05, -0.02, 0.03])
    Dinv = np.linalg.inv(D)
    moved = Frame(f.points @ Dinv[:3, :3].T + Dinv[:3, 3], f.colors, f.timestamp, f.intrinsics,
                  f.camera_pose @ D, f.image_size, f.index)
    T = rt._to_reference_camera(moved)
    assert np.allclose(T, D, atol=1e-9)
    for a, b in zip(rt._clouds(f), rt._clouds(moved, T)):
        assert torch.allclose(a, b, atol=1e-5)
    back = dets[1].grasps.transform(Dinv).transform(T)
    assert np.allclose(back.translations, dets[1].grasps.translations, atol=1e-9)
    out = trk.update(moved, type(dets[1])(dets[1].grasps.transform(Dinv)))
    assert len(out) == 5  # outputs come back in the moved camera's frame, as valid grasps


def test_pick_nearest_takes_the_closest_of_the_well_scoring_detections(tmp_path, tiny, window):
    from tracking_zoo.geometry import pairwise_grasp_distance

    frames, dets = as_frames(window)
    plain_kw = dict(refine=False, drop_from_below=False, camera_compensation=False)  # every detection, as given
    wide = _tiny_tracker(tmp_path, tiny, pick="nearest", pick_margin=1e9, **plain_kw)  # every detection qualifies
    targets = _targets(dets[0])
    wide.reset(frames[0], dets[0], targets)
    out = wide.update(frames[1], dets[1])
    g = dets[1].grasps
    dt, dR = pairwise_grasp_distance(targets.translations, targets.rotation_matrices, g.translations, g.rotation_matrices)
    nearest = g[(dt / 0.03 + dR / np.deg2rad(30)).argmin(1)]
    assert np.allclose(out.translations, nearest.translations)  # with an open margin: the nearest-neighbour pick
    same_weights = dict(checkpoint=str(tmp_path / "gnn.pt"), model=tiny, num_threads=1, **plain_kw)
    narrow = GnnTracker(TrackerConfig(pick="nearest", pick_margin=0.0, **same_weights))
    plain = GnnTracker(TrackerConfig(**same_weights))
    for trk in (narrow, plain):
        trk.reset(frames[0], dets[0], targets)
    assert np.allclose(narrow.update(frames[1], dets[1]).translations, plain.update(frames[1], dets[1]).translations)
    with pytest.raises(Exception, match="pick"):
        _tiny_tracker(tmp_path, tiny, pick="mean")


@pytest.mark.parametrize("pose_code", [True, False])
def test_pose_code_switch_reaches_the_features(tmp_path, tiny, window, pose_code):
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, pose_code=pose_code)
    rt = trk._rt
    enc, crop = rt._clouds(frames[0])
    with torch.inference_mode():
        scene = rt.net.features.encode(enc[..., :3], enc[..., 3:])
        before = rt._feats(scene, crop, dets[0].grasps[:8])
        for p in rt.net.features.pose.parameters():
            p.add_(0.5)  # a different pose code
        after = rt._feats(scene, crop, dets[0].grasps[:8])
    assert torch.equal(before, after) != pose_code


def test_follow_matches_only_near_the_last_estimate_and_widens_while_lost(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    kw = dict(refine=False, drop_from_below=False, camera_compensation=False, follow=True, follow_radius=1e-3)
    trk = _tiny_tracker(tmp_path, tiny, **kw)
    targets = _targets(dets[0])
    trk.reset(frames[0], dets[0], targets)
    out = trk.update(frames[0], dets[0])  # the reference frame again: each target is a detection 0 m away
    assert np.allclose(out.translations, targets.translations)  # the only candidate within 1 mm
    rt = trk._rt
    shift = np.eye(4)
    shift[:3, 3] = 0.05
    shifted = type(dets[0])(dets[0].grasps.transform(shift))
    assert len(trk.update(frames[0], shifted)) == 0  # every detection moved 5 cm x sqrt(3): lost
    assert (rt.lost_for == 1).all()
    rt.cfg.follow_radius = 0.05  # the lost targets' window is twice this now: 10 cm > 8.7 cm
    assert len(trk.update(frames[0], shifted)) == 5


def test_follow_places_the_reference_pose_code_at_the_estimate(tmp_path, tiny, window):
    """Moving a target's estimate changes its query (the pose code), not its reference parts."""
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, refine=False, follow=True)
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    rt = trk._rt
    parts = rt.ref_parts.clone()
    with torch.inference_mode():
        feats = lambda idx: rt.ref[:, 5:][:, torch.as_tensor(idx)]  # noqa: E731 (the context's own features)
        _, S0, _ = rt._follow_scores(dets[0].grasps[5:], feats)
        rt.estimate[0] = rt.estimate[0].copy()
        rt.estimate[0][:3, 3] += [0.1, 0.0, 0.0]
        _, S1, _ = rt._follow_scores(dets[0].grasps[5:], feats)
    assert torch.equal(parts, rt.ref_parts)
    assert not np.allclose(S0[0], S1[0]) and np.allclose(S0[1:], S1[1:])


def test_transfer_needs_follow_and_moves_the_estimate(tmp_path, tiny, window):
    from tracking_zoo.errors import ConfigError

    with pytest.raises(ConfigError, match="follow"):
        _tiny_tracker(tmp_path, tiny, output="transfer")
    with pytest.raises(ConfigError, match="output"):
        _tiny_tracker(tmp_path, tiny, output="detection")
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, refine=False, follow=True, output="transfer", transfer_min_inliers=1)
    targets = _targets(dets[0])
    trk.reset(frames[0], dets[0], targets)
    out = trk.update(frames[1], dets[1])
    rt = trk._rt
    for g, k in zip(out, out.track_ids - 10):
        assert np.allclose(g.poses[0], rt.estimate[k])  # the output is the new estimate
        assert rt.lost_for[k] == 0 and rt.last_best[k] >= 1  # supported by at least one context match
    R = out.rotation_matrices
    assert np.allclose(np.einsum("nji,njk->nik", R, R), np.eye(3), atol=1e-9)


def test_transfer_moves_the_estimate_without_output_below_the_output_support(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    kw = dict(refine=False, follow=True, output="transfer", transfer_min_inliers=1)
    trk = _tiny_tracker(tmp_path, tiny, transfer_output_inliers=10**6, **kw)
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    before = [e.copy() for e in trk._rt.estimate]
    assert len(trk.update(frames[1], dets[1])) == 0  # no motion has a million supporters
    moved = [not np.allclose(a, b) for a, b in zip(before, trk._rt.estimate)]
    assert any(moved) and (trk._rt.lost_for[np.nonzero(moved)[0]] == 0).all()


def test_follow_detections_keeps_the_nearest_to_the_estimate(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, refine=False, drop_from_below=False, camera_compensation=False, follow=True,
                        follow_detections=3)
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    rt = trk._rt
    g = dets[1].grasps
    with torch.inference_mode():
        enc, crop = rt._clouds(frames[1])
        full = rt._feats(rt.net.features.encode(enc[..., :3], enc[..., 3:]), crop, g)
        asked = []
        fd, S, local = rt._follow_scores(g, lambda idx: asked.append(idx) or full[:, torch.as_tensor(idx)])
    near_any = set()
    for k in range(5):
        near = np.argsort(np.linalg.norm(g.translations - rt.estimate[k][:3, 3], axis=1))[:3]
        assert sorted(np.nonzero(np.isfinite(S[k]))[0].tolist()) == sorted(near.tolist())
        near_any |= set(near.tolist())
        assert local[k][2].shape[1] == 3
    # features only for the detections some target looks at, the others left at zero
    assert len(asked) == 1 and sorted(asked[0].tolist()) == sorted(near_any)
    assert torch.equal(fd[0, asked[0]], full[0, asked[0]]) and not fd[0, [i for i in range(len(g)) if i not in near_any]].any()


@pytest.mark.parametrize("mutual", [True, False])
def test_transfer_votes_from_mutual_or_all_best_matches(tmp_path, tiny, window, mutual, monkeypatch):
    import tz_gnn.transfer as transfer

    seen = []
    real = transfer.estimate_motion
    monkeypatch.setattr(transfer, "estimate_motion", lambda src, dst, *a, **k: seen.append(len(src)) or real(src, dst, *a, **k))
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, refine=False, follow=True, output="transfer", transfer_mutual=mutual)
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    trk.update(frames[1], dets[1])
    context = len(trk._rt.ref_poses) - 5
    assert len(seen) == 5 and all(n <= context for n in seen)
    assert all(n == context for n in seen) != mutual  # without mutuality every context grasp votes


def test_follow_keeps_each_targets_last_motion_in_pick_mode_too(tmp_path, tiny, window):
    """The estimate and its frame-to-frame motion (what follow_velocity extrapolates) are kept by one
    rule whatever the output: after two tracked frames the motion is the step between them."""
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, refine=False, follow=True, follow_velocity=True)
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    rt = trk._rt
    trk.update(frames[1], dets[1])
    first = [e.copy() for e in rt.estimate]
    out = trk.update(frames[2], dets[2])
    assert len(out) == 5
    for k in range(5):
        assert np.allclose(rt.motion[k], rt.estimate[k] @ np.linalg.inv(first[k]), atol=1e-9)


def test_transfer_with_align_outputs_its_aligned_estimate(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    kw = dict(refine=False, follow=True, output="transfer", transfer_min_inliers=1)
    plain = _tiny_tracker(tmp_path, tiny, **kw)
    aligned = _tiny_tracker(tmp_path, tiny, align_dist=0.015, align_min_fitness=0.0, **kw)
    outs = []
    for trk in (plain, aligned):
        trk.reset(frames[0], dets[0], _targets(dets[0]))
        outs.append(trk.update(frames[1], dets[1]))
    assert len(outs[1]) and outs[0].track_ids.tolist() == outs[1].track_ids.tolist()  # align moves, never drops
    for g, k in zip(outs[1], outs[1].track_ids - 10):
        assert np.allclose(g.poses[0], aligned._rt.estimate[k])
    assert not np.allclose(outs[0].poses, outs[1].poses)


def test_hypotheses_are_the_motions_that_carry_matched_grasps_onto_their_detections(tmp_path, tiny, window):
    from tracking_zoo.conventions import GRIPPER_FLIP

    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, refine=False, follow=True, output="transfer", align_dist=0.015,
                        align_rescue=0.7, align_hypotheses=1)
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    rt = trk._rt
    det = dets[1].grasps
    cols = np.array([3, 7, 9])
    s_target = np.array([0.1, 0.9, 0.2])  # the target's best detection: column 1 (detection 7)
    S_ctx = np.array([[0.0, 0.1, 0.8], [0.5, 0.2, 0.1]])  # mutual best: rows 0 -> col 2, 1 -> col 0
    ctx_rows = np.array([5, 6])
    hyp = rt._hypotheses(0, (None, cols, S_ctx, ctx_rows, s_target), det)
    assert len(hyp) == 4  # one own match and one context match, each with the gripper flip both ways
    F = np.eye(4)
    F[:3, :3] = GRIPPER_FLIP
    assert np.allclose(hyp[0] @ rt.ref_poses[0], det.poses[7]) and np.allclose(hyp[1] @ rt.ref_poses[0], det.poses[7] @ F)
    assert np.allclose(hyp[2] @ rt.ref_poses[5], det.poses[9])  # the better mutual pair (score 0.8)
    assert rt._hypotheses(0, None, det) == []


def test_refiner_with_crop_geometry_remembers_crops_and_uses_them(tmp_path, tiny, window):
    """model.refine_geometry: each pool entry keeps its crop (S, 3) + validity (S,), memory stays
    bounded, and a refiner whose heads are not the identity moves the outputs it is handed."""
    frames, dets = as_frames(window)
    geo = type(tiny)(**{**asdict(tiny), "refine_geometry": 8})
    net = GnnNet(geo)
    torch.manual_seed(0)
    for head in (net.refiner.to_rot, net.refiner.to_t):
        torch.nn.init.normal_(head[-1].weight, std=0.1)
    path = tmp_path / "geo.pt"
    save_checkpoint(path, {"state_dict": net.state_dict(), "arch": asdict(geo)}, {"lost_threshold": -5.0})
    kw = dict(model=geo, num_threads=1, memory_size=3)
    trk = GnnTracker(TrackerConfig(checkpoint=str(path), **kw))
    plain = GnnTracker(TrackerConfig(checkpoint=str(path), refine=False, **kw))
    for t in (trk, plain):
        t.reset(frames[0], dets[0], _targets(dets[0]))
    for _ in range(2):
        for f, d in zip(frames[1:], dets[1:]):
            out, ref = trk.update(f, d), plain.update(f, d)
    assert sorted(out.track_ids.tolist()) == list(range(10, 15))
    assert sorted(ref.track_ids.tolist()) == list(range(10, 15))
    a, b = np.argsort(out.track_ids), np.argsort(ref.track_ids)
    assert not np.allclose(out.translations[a], ref.translations[b])
    for pool in trk._rt.pools:
        assert 2 <= len(pool) <= 3 and len(pool.crops) == len(pool)
        loc, valid = pool.crops[-1]
        assert tuple(loc.shape) == (geo.crop_samples, 3) and tuple(valid.shape) == (geo.crop_samples,)


def test_two_runs_with_alignment_are_bit_identical(tmp_path, tiny, window):
    """num_threads=1 also sets open3d's process-wide threads: two trackers fed the same frames give
    the very same outputs, ICP alignment included."""
    import open3d as o3d

    frames, dets = as_frames(window)
    kw = dict(refine=True, follow=True, output="transfer", transfer_min_inliers=1, align_dist=0.015, align_rescue=0.7)
    first = _tiny_tracker(tmp_path, tiny, **kw)  # writes the random weights both trackers load
    runs = []
    for trk in (first, GnnTracker(TrackerConfig(checkpoint=str(tmp_path / "gnn.pt"), model=tiny, num_threads=1, **kw))):
        assert o3d.utility.get_max_threads() == 1
        trk.reset(frames[0], dets[0], _targets(dets[0]))
        runs.append([trk.update(f, d) for f, d in zip(frames[1:], dets[1:])])
    assert any(len(o) for o in runs[0])
    for a, b in zip(*runs):
        assert np.array_equal(a.track_ids, b.track_ids) and np.array_equal(a.poses, b.poses)
