from dataclasses import asdict

import numpy as np
import pytest
import torch

from tracking_zoo.errors import ConfigError, InputError
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.paths import project_root
from omegaconf import OmegaConf
from tz_gnn import GnnTracker, TrackerConfig
from tz_gnn.settings import MOVED_KEYS, InputsConfig
from tz_gnn.checkpoint import save_checkpoint
from tz_gnn.model import GnnNet

from .conftest import as_frames

PICK = {"pipeline": "pick"}
NEVER_LOST = {"pipeline": "pick", "pick.lost_threshold": -1e9}  # the pick pipeline where the network decides every output
HYBRID_VOTES = {"pipeline": "hybrid", "hybrid.align.dist": 0.0, "hybrid.votes.min_inliers": 1}  # the correspondence votes alone


def _targets(det, n=5):
    return det.grasps[np.arange(n)].with_columns(track_ids=np.arange(10, 10 + n))


def _weights(tmp_path, tiny, name="gnn.pt", edit=None) -> str:
    torch.manual_seed(0)
    net = GnnNet(tiny)
    if edit is not None:
        edit(net)
    path = tmp_path / name if name == "gnn.pt" else tmp_path / name.removesuffix(".pt") / "gnn.pt"  # a manifest each
    path.parent.mkdir(exist_ok=True)
    save_checkpoint(path, {"state_dict": net.state_dict(), "arch": asdict(tiny)}, {"lost_threshold": -5.0})
    return str(path)


def _config(checkpoint, tiny, options=None) -> TrackerConfig:
    """The tracker config with weights ``checkpoint``, the tiny architecture and ``options`` by dotted key."""
    return TrackerConfig(checkpoint=checkpoint, model=tiny, num_threads=1).with_options(options or {})


def _tiny_tracker(tmp_path, tiny, options=None):
    return GnnTracker(_config(_weights(tmp_path, tiny), tiny, options))


def _run(trk, frames, dets, targets=None):
    trk.reset(frames[0], dets[0], _targets(dets[0]) if targets is None else targets)
    return [trk.update(f, d) for f, d in zip(frames[1:], dets[1:])]


def test_python_defaults_are_the_shipped_config():
    """TrackerConfig() and tz_gnn/defaults.yaml (through an experiment) build the same tracker, and
    TrainConfig() is configs/train/gnn.yaml's train block."""
    from tracking_zoo.config import compose, plugin_config, validate_train_block
    from tz_gnn.settings import TrainConfig

    cfg = compose(project_root() / "configs/experiment/quickstart.yaml")
    assert plugin_config("tracker", cfg.tracker)[1] == TrackerConfig()
    train = compose(project_root() / "configs/train/gnn.yaml")
    assert validate_train_block(train, TrainConfig) == TrainConfig()


def test_choices_are_checked_from_python_and_from_configs():
    from tracking_zoo.config import compose

    for key, value in (("pipeline", "transfer"), ("pick.match_to", "nearest"), ("refiner.kind", "both"),
                       ("inputs.features", "both")):
        with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
            TrackerConfig().with_options({key: value})
        with pytest.raises(ConfigError, match=key.rpartition(".")[2]):
            compose(project_root() / "configs/experiment/quickstart.yaml", [f"tracker.{key}={value}"])
    with pytest.raises(ConfigError, match=r"tracker\.inputs\.features=.both"):
        TrackerConfig(inputs=InputsConfig(features="both"))  # nested dataclasses built in Python are checked too
    with pytest.raises(ConfigError, match="detector_feature_dim"):
        GnnTracker(TrackerConfig().with_options({"checkpoint": "", "inputs.features": "detector"}))


def test_an_option_of_the_old_flat_block_names_its_new_key():
    """Options given the flat way (before tracker.hybrid / pick / refiner / inputs) are refused with the key
    they moved to; a removed one with why, from Python and from the command line alike."""
    from tracking_zoo.config import compose

    with pytest.raises(ConfigError, match=r"tracker\.align_dist is now tracker\.hybrid\.align\.dist"):
        TrackerConfig().with_options({"align_dist": 0.0})
    with pytest.raises(ConfigError, match=r"tracker\.follow_radius is now tracker\.hybrid\.follow\.radius \(pick\.follow"):
        TrackerConfig().with_options({"follow_radius": 0.1})
    with pytest.raises(ConfigError, match=r"geo_iterations was removed: .*gnn-geometric-refiner"):
        TrackerConfig().with_options({"geo_iterations": 2})
    with pytest.raises(ConfigError, match=r"from the command line\): tracker\.align_dist is now tracker\.hybrid\.align\.dist"):
        compose(project_root() / "configs/experiment/quickstart.yaml", ["tracker.name=gnn", "tracker.align_dist=0"])
    schema, absent = OmegaConf.structured(TrackerConfig), object()
    for new in MOVED_KEYS.values():  # every key named is an option of the nested block
        assert OmegaConf.select(schema, new, default=absent) is not absent, new


def test_pick_tracks_every_target_with_its_id_for_longer_than_its_memory(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, {"refiner.memory_size": 2, **NEVER_LOST})
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    for _ in range(3):  # 9 updates: more than the pool holds
        for f, d in zip(frames[1:], dets[1:]):
            out = trk.update(f, d)
            assert isinstance(out, GraspGroup)
            assert sorted(out.track_ids.tolist()) == list(range(10, 15))
            R = out.rotation_matrices
            assert np.allclose(np.einsum("nji,njk->nik", R, R), np.eye(3), atol=1e-6)


def test_memory_pool_stays_bounded_and_samples_its_past_in_order():
    from tz_gnn.refiners import Pool

    pool = Pool(4)
    for i in range(11):
        pool.add(i, None, np.eye(3), np.zeros(3))
        assert 1 <= len(pool) <= 4
    assert pool.frames[-1] == 10 and pool.frames == sorted(pool.frames)
    s = pool.sample(3)
    assert s == sorted(s) and s[0] == 0 and s[-1] == len(pool) - 1
    assert Pool(4).sample(2) == []


def test_pick_outputs_exactly_the_targets_scoring_at_least_the_threshold(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    open_trk = _tiny_tracker(tmp_path, tiny, {"refine": False, **NEVER_LOST})
    open_trk.reset(frames[0], dets[0], _targets(dets[0]))
    out = open_trk.update(frames[1], dets[1])
    scores = open_trk.last_scores.copy()
    assert len(out) == 5 and np.allclose(np.sort(out.scores), np.sort(scores))
    th = float(np.median(scores))
    trk = _tiny_tracker(tmp_path, tiny, {"refine": False, "pick.lost_threshold": th, **PICK})
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    assert sorted(trk.update(frames[1], dets[1]).track_ids.tolist()) == sorted((10 + np.nonzero(scores >= th)[0]).tolist())
    never = _tiny_tracker(tmp_path, tiny, {"pick.lost_threshold": 1e6, **PICK})
    assert all(len(o) == 0 for o in _run(never, frames, dets))


def test_pick_without_refinement_returns_detections(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, {"refine": False, "global_features": False, **NEVER_LOST})
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    out = trk.update(frames[1], dets[1])
    det_t = dets[1].grasps.translations
    assert len(out) == 5
    assert all(np.min(np.linalg.norm(det_t - t, axis=1)) < 1e-9 for t in out.translations)


def test_refinement_moves_the_picks_off_the_detections(tmp_path, tiny, window):
    """A refiner whose heads are not the identity changes the outputs it is handed (both pipelines)."""
    frames, dets = as_frames(window)

    def heads(net):
        for head in (net.refiner.to_rot, net.refiner.to_t):
            torch.nn.init.normal_(head[-1].weight, std=0.1)

    path = _weights(tmp_path, tiny, "heads.pt", heads)
    for kw in (NEVER_LOST, HYBRID_VOTES):
        outs = [_run(GnnTracker(_config(path, tiny, {"refine": r, **kw})), frames, dets)[0] for r in (True, False)]
        assert len(outs[0]) and outs[0].track_ids.tolist() == outs[1].track_ids.tolist()
        assert not np.allclose(outs[0].translations, outs[1].translations)


def test_shipped_checkpoint_loads_and_runs(window):
    cfg = TrackerConfig()
    if not (project_root() / cfg.checkpoint).is_file():
        pytest.fail(f"no shipped checkpoint at {cfg.checkpoint}")
    frames, dets = as_frames(window)
    for pipeline in ("hybrid", "pick"):
        trk = GnnTracker(TrackerConfig(pipeline=pipeline))
        assert trk.manifest["steps"] > 0
        outs = _run(trk, frames, dets)
        assert all(set(o.track_ids.tolist()) <= set(range(10, 15)) for o in outs)
        for o in outs:
            R = o.rotation_matrices
            assert np.allclose(np.einsum("nji,njk->nik", R, R), np.eye(3), atol=1e-6)


def test_max_jump_gate_loses_then_reacquires_without_gate(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, {"pick.max_jump": 1e-6, **NEVER_LOST})  # no frame-1 detection sits on a target
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    assert len(trk.update(frames[1], dets[1])) == 0
    assert len(trk.update(frames[2], dets[2])) == 5  # after a lost frame the gate is open


def test_match_to_previous_matches_against_the_last_picks(tmp_path, tiny, window):
    """The first update matches both ways against the reference; from the second on, match_to=previous
    matches against the previous picks and detections, so the scores differ."""
    frames, dets = as_frames(window)
    scores = {}
    for match_to in ("reference", "previous"):
        trk = _tiny_tracker(tmp_path, tiny, {"pick.match_to": match_to, "refine": False, **NEVER_LOST})
        trk.reset(frames[0], dets[0], _targets(dets[0]))
        scores[match_to] = []
        for f, d in zip(frames[1:], dets[1:]):
            assert len(trk.update(f, d)) == 5
            scores[match_to].append(trk.last_scores.copy())
    assert np.array_equal(scores["reference"][0], scores["previous"][0])
    assert not np.allclose(scores["reference"][1], scores["previous"][1])


def test_match_to_follow_scores_only_detections_near_each_targets_last_output(tmp_path, tiny, window):
    """match_to=follow: each pick lies within pick.follow.radius of the target's last output (the targets are
    reference detections, so an output is its pick); matched against all detections the picks scatter."""
    frames, dets = as_frames(window)
    far = {}
    for match_to in ("follow", "reference"):
        trk = _tiny_tracker(tmp_path, tiny, {"pick.match_to": match_to, "refine": False, "pick.follow.radius": 0.03,
                                             "pick.follow.detections": 0, **NEVER_LOST})
        trk.reset(frames[0], dets[0], _targets(dets[0]))
        last = dict(zip(range(10, 15), _targets(dets[0]).translations))  # kept while a target is lost
        lost = dict.fromkeys(last, 0)
        far[match_to], outputs = 0, 0
        for f, d in zip(frames[1:], dets[1:]):
            out = trk.update(f, d)
            for tid in lost:
                lost[tid] += 1
            for tid, t in zip(out.track_ids.tolist(), out.translations):
                far[match_to] += int(np.linalg.norm(t - last[tid]) > 0.03 * lost[tid] + 1e-9)  # the radius widens while lost
                last[tid], lost[tid] = t, 0
            outputs += len(out)
        assert outputs > 0
    assert far["follow"] == 0 and far["reference"] > 0


def test_a_moved_camera_is_brought_back_to_the_reference_camera(tmp_path, tiny, window):
    """The same observation from a camera moved by D gives the same picks, returned in the moved camera."""
    from scipy.spatial.transform import Rotation

    from tracking_zoo import Frame
    from tracking_zoo.geometry import make_pose

    frames, dets = as_frames(window)
    D = make_pose(Rotation.from_euler("xyz", [0.1, -0.2, 0.3]).as_matrix(), [0.05, -0.02, 0.03])
    Dinv = np.linalg.inv(D)
    f = frames[1]
    moved = Frame(f.points @ Dinv[:3, :3].T + Dinv[:3, 3], f.colors, f.timestamp, f.intrinsics,
                  f.camera_pose @ D, f.image_size, f.index)
    outs = []
    for frame, det in ((f, dets[1]), (moved, type(dets[1])(dets[1].grasps.transform(Dinv)))):
        trk = _tiny_tracker(tmp_path, tiny, {"refine": False, **NEVER_LOST})
        trk.reset(frames[0], dets[0], _targets(dets[0]))
        outs.append((trk.update(frame, det), trk.last_scores.copy()))
    (a, sa), (b, sb) = outs
    assert np.allclose(sa, sb, atol=1e-4) and a.track_ids.tolist() == b.track_ids.tolist()
    assert np.allclose(Dinv @ a.poses, b.poses, atol=1e-9)


@pytest.mark.parametrize("pose_code", [True, False])
def test_pose_code_switch_reaches_the_scores(tmp_path, tiny, window, pose_code):
    """Two checkpoints that differ only in the pose MLP score alike exactly when the pose code is off."""
    frames, dets = as_frames(window)

    def shift_pose(net):
        with torch.no_grad():
            for p in net.features.pose.parameters():
                p.add_(0.5)

    scores = []
    for path in (_weights(tmp_path, tiny, "a.pt"), _weights(tmp_path, tiny, "b.pt", shift_pose)):
        trk = GnnTracker(_config(path, tiny, {"inputs.pose_code": pose_code, "refine": False, **NEVER_LOST}))
        trk.reset(frames[0], dets[0], _targets(dets[0]))
        trk.update(frames[1], dets[1])
        scores.append(trk.last_scores.copy())
    assert np.array_equal(scores[0], scores[1]) != pose_code


def test_hybrid_outputs_voted_motions_with_their_support(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    outs = _run(_tiny_tracker(tmp_path, tiny, {"refine": False, **HYBRID_VOTES}), frames, dets)
    assert any(len(o) for o in outs)
    for o in outs:
        assert set(o.track_ids.tolist()) <= set(range(10, 15))
        assert np.all(o.scores >= 1) and np.array_equal(o.scores, np.round(o.scores))  # vote counts
        R = o.rotation_matrices
        assert np.allclose(np.einsum("nji,njk->nik", R, R), np.eye(3), atol=1e-9)
    hidden = _run(_tiny_tracker(tmp_path, tiny, {"refine": False, "hybrid.votes.output_inliers": 10**6, **HYBRID_VOTES}),
                  frames, dets)
    assert all(len(o) == 0 for o in hidden)  # the estimates move, nothing has a million supporters


@pytest.mark.parametrize("mutual", [True, False])
def test_hybrid_votes_from_mutual_or_all_best_matches(tmp_path, tiny, window, mutual, monkeypatch):
    import tz_gnn.transfer as transfer

    seen = []
    real = transfer.estimate_motion
    monkeypatch.setattr(transfer, "estimate_motion", lambda src, dst, *a, **k: seen.append(len(src)) or real(src, dst, *a, **k))
    frames, dets = as_frames(window)
    trk = _tiny_tracker(tmp_path, tiny, {"refine": False, "hybrid.votes.mutual": mutual, "hybrid.follow.context": 0.0,
                                         "inputs.drop_from_below": False, **HYBRID_VOTES})
    trk.reset(frames[0], dets[0], _targets(dets[0]))
    trk.update(frames[1], dets[1])
    context = len(dets[0].grasps)  # every reference detection is context (none dropped, none too far)
    assert len(seen) == 5 and all(n <= context for n in seen)
    assert all(n == context for n in seen) != mutual  # without mutuality every context grasp votes


def test_hybrid_follows_a_shifted_scene_by_icp_from_the_last_estimate(tmp_path, tiny, window):
    """With no votes ever (align_only), every output is the ICP of the target's reference neighbourhood
    from its last estimate: the reference frame moved by 8 mm gives the targets moved by 8 mm."""
    from tracking_zoo import Detections, Frame

    frames, dets = as_frames(window)
    f0 = frames[0]
    shift = np.array([0.008, -0.004, 0.0])
    moved = Frame(f0.points + shift.astype(np.float32), f0.colors, 0.1, f0.intrinsics, f0.camera_pose, f0.image_size, 1)
    shifted = dets[0].grasps.transform(np.block([[np.eye(3), shift[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]]))
    trk = _tiny_tracker(tmp_path, tiny, {"refine": False, "hybrid.votes.min_inliers": 10**6, "hybrid.align.rescue": 0.5})
    targets = _targets(dets[0])
    trk.reset(f0, dets[0], targets)
    out = trk.update(moved, Detections(shifted))
    assert len(out) >= 3 and np.all(out.scores >= 0.5)  # ICP fitness
    idx = out.track_ids - 10
    assert np.allclose(out.translations, targets.translations[idx] + shift, atol=2e-3)
    assert np.allclose(out.rotation_matrices, targets.rotation_matrices[idx], atol=0.05)


def test_hybrid_reacquires_a_target_from_its_best_matching_detections(tmp_path, tiny, window):
    """A jump of 8 cm is beyond the ICP from the last estimate: without votes the targets are lost,
    unless re-acquisition starts the ICP at detections, here all of them (the tiny net's scores are
    random), which brings most targets onto the jump (a patch can also fit a larger face elsewhere)."""
    from tracking_zoo import Detections, Frame

    frames, dets = as_frames(window)
    f0 = frames[0]
    shift = np.array([0.08, 0.0, 0.0])
    moved = Frame(f0.points + shift.astype(np.float32), f0.colors, 0.1, f0.intrinsics, f0.camera_pose, f0.image_size, 1)
    shifted = Detections(dets[0].grasps.transform(np.block([[np.eye(3), shift[:, None]], [np.zeros((1, 3)), np.ones((1, 1))]])))
    targets = _targets(dets[0])
    kw = {"refine": False, "hybrid.votes.min_inliers": 10**6, "hybrid.align.rescue": 0.9, "hybrid.follow.detections": 0}
    lost = _tiny_tracker(tmp_path, tiny, {"hybrid.reacquire.detections": 0, **kw})
    lost.reset(f0, dets[0], targets)
    assert len(lost.update(moved, shifted)) == 0
    trk = _tiny_tracker(tmp_path, tiny, {"hybrid.reacquire.detections": len(shifted.grasps), **kw})
    trk.reset(f0, dets[0], targets)
    out = trk.update(moved, shifted)
    assert len(out) >= 3 and np.all(out.scores >= 0.9)  # ICP fitness
    err = np.linalg.norm(out.translations - targets.translations[out.track_ids - 10] - shift, axis=1)
    assert (err <= 3e-3).sum() >= 3
    # a minimum score above every score leaves no detection to start from
    gated = _tiny_tracker(tmp_path, tiny, {"hybrid.reacquire.detections": len(shifted.grasps),
                                           "hybrid.reacquire.min_score": 1e9, **kw})
    gated.reset(f0, dets[0], targets)
    assert len(gated.update(moved, shifted)) == 0


def test_hybrid_with_align_moves_but_never_drops_the_voted_targets(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    plain = _run(_tiny_tracker(tmp_path, tiny, {"refine": False, **HYBRID_VOTES}), frames, dets)[0]
    kw = {**HYBRID_VOTES, "hybrid.align.dist": 0.015, "hybrid.align.min_fitness": 0.0, "hybrid.align.rescue": 0.0}
    aligned = _run(_tiny_tracker(tmp_path, tiny, {"refine": False, **kw}), frames, dets)[0]
    assert len(aligned) and plain.track_ids.tolist() == aligned.track_ids.tolist()
    assert not np.allclose(plain.poses, aligned.poses)


def test_two_runs_with_alignment_are_bit_identical(tmp_path, tiny, window):
    """num_threads=1 also sets open3d's process-wide threads: two trackers fed the same frames give
    the very same outputs, ICP alignment and refinement included."""
    import open3d as o3d

    frames, dets = as_frames(window)
    runs = []
    for _ in range(2):
        trk = _tiny_tracker(tmp_path, tiny, {"hybrid.votes.min_inliers": 1})
        assert o3d.utility.get_max_threads() == 1
        runs.append(_run(trk, frames, dets))
    assert any(len(o) for o in runs[0])
    for a, b in zip(*runs):
        assert np.array_equal(a.track_ids, b.track_ids) and np.array_equal(a.poses, b.poses)


def test_update_before_reset_is_an_input_error(tmp_path, tiny, window):
    frames, dets = as_frames(window)
    with pytest.raises(InputError, match="reset"):
        _tiny_tracker(tmp_path, tiny).update(frames[1], dets[1])


@pytest.mark.parametrize("preset, detections, dim, log", [
    ("table1_gnn_graspnet", "graspnet_detections", 256, False),
    ("table1_gnn_contact_graspnet", "contact_graspnet_detections", 128, True),
])
def test_shipped_detector_feature_checkpoint_tracks_on_its_detectors_detections(window, request, preset, detections,
                                                                               dim, log):
    """configs/experiment/<preset>.yaml: the shipped checkpoint trained on a detector's frozen features (their
    signed log for contact_graspnet's) runs on that detector's own detections of a rendered scene, in both
    pipelines, and refuses detections without those features or with another detector's."""
    from omegaconf import OmegaConf

    from tracking_zoo.config import build, compose

    cfg = compose(project_root() / f"configs/experiment/{preset}.yaml")
    frames, _ = as_frames(window)
    dets = request.getfixturevalue(detections)
    assert dets[0].seed_features.shape == (len(dets[0].grasps), dim)
    # pick: never lost (its val-chosen threshold outputs almost nothing), so every pick is the network's
    for pipeline, extra in (("hybrid", {}), ("pick", {"pick": {"lost_threshold": -1e9}})):
        trk = build("tracker", OmegaConf.merge(cfg.tracker, {"pipeline": pipeline, **extra}))
        model = trk.manifest["config"]["model"]
        assert model["detector_feature_dim"] == dim and model.get("detector_feature_log", False) == log
        assert trk.manifest["steps"] > 0
        outs = _run(trk, frames, dets)
        assert all(set(o.track_ids.tolist()) <= set(range(10, 15)) for o in outs)
        assert sum(len(o) for o in outs) >= 5  # the targets are output, not all lost at once
    with pytest.raises(InputError, match="seed_features"):
        trk.update(frames[1], type(dets[1])(dets[1].grasps))  # detections without the features it was trained on
    other = 384 - dim  # 128 <-> 256: the other detector's width
    with pytest.raises(ConfigError, match=f"{other}-d features"):
        trk.update(frames[1], type(dets[1])(dets[1].grasps, seed_features=np.zeros((len(dets[1].grasps), other), np.float32),
                                          global_feature=np.zeros(other, np.float32)))


def test_pick_moves_each_pick_by_its_targets_anchor_offset(window, graspnet_detections):
    """With the detector's features a target takes the seed feature of its anchor (the nearest reference
    detection). Shown the reference frame again, the shipped checkpoint picks the anchors, and with
    anchor_offset the outputs are the targets themselves, not their anchors."""
    from omegaconf import OmegaConf
    from scipy.spatial.transform import Rotation

    from tracking_zoo.config import build, compose

    cfg = compose(project_root() / "configs/experiment/table1_gnn_graspnet.yaml")
    frames, _ = as_frames(window)
    det = graspnet_detections[0]
    local = np.eye(4)
    local[:3, :3] = Rotation.from_euler("x", 20, degrees=True).as_matrix()
    local[:3, 3] = [0.0, 0.01, 0.0]
    targets = _targets(det, 5)
    targets = targets.with_poses(targets.poses @ local)  # off their detections by 1 cm, 20 deg
    out = {}
    for offset in (False, True):
        trk = build("tracker", OmegaConf.merge(cfg.tracker, {"pipeline": "pick", "refine": False,
                                                             "pick": {"lost_threshold": -1e9, "anchor_offset": offset}}))
        trk.reset(frames[0], det, targets)
        out[offset] = trk.update(frames[0], det)
        assert out[offset].track_ids.tolist() == list(range(10, 15))
    on_target = lambda g: np.linalg.norm(g.translations - targets.translations, axis=1) < 1e-4  # noqa: E731
    assert not on_target(out[False]).any()  # without the offset every output is a detection
    assert on_target(out[True]).sum() >= 3
