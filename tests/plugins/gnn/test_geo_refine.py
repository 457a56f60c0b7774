import numpy as np
import pytest
import torch

from tracking_zoo.errors import CheckpointError
from tracking_zoo.geometry import grasp_rotation_distance, make_pose
from tracking_zoo.paths import project_root
from tz_gnn import GnnTracker, TrackerConfig
from tz_gnn.align import ReferenceAligner
from tz_gnn.geo_refine import CUR_RADIUS, POINTS, GeometricRefinement, GeoRefiner, crop_in_frame, load_geo_refiner
from tz_gnn.geo_refine_train import GeoTrainConfig, compose, correction_loss, crops_at, random_errors

from .conftest import as_frames

SHIPPED = project_root() / TrackerConfig().refiner.geometry_checkpoint


def _shipped_refiner() -> GeoRefiner:
    if not SHIPPED.is_file():
        pytest.fail(f"no shipped geometric refiner at {SHIPPED}")
    return load_geo_refiner(SHIPPED, "tracker.refiner.geometry_checkpoint")


def test_crop_in_frame_gives_the_points_near_the_pose_in_its_frame():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.2, 0.2, (5000, 3))
    pose = make_pose(np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]]), np.array([0.05, 0.0, 0.02]))
    crop = crop_in_frame(pts, pose, 0.06, 128, rng)
    assert crop.shape == (128, 3) and crop.dtype == np.float32
    assert np.linalg.norm(crop, axis=1).max() <= 0.06 + 1e-6
    back = crop @ pose[:3, :3].T + pose[:3, 3]  # every drawn point is one of the cloud's
    assert np.abs(back[:, None] - pts[None]).max(-1).min(1).max() < 1e-6
    assert crop_in_frame(pts[:5], pose, 0.06, 128, rng) is None


def test_training_samples_put_the_current_crop_on_the_reference_crop(tmp_path):
    """make_sequence's labels: a reference crop lies on its current crop (in the true pose's frame)
    within a few mm, and 2 cm off it does not."""
    from scipy.spatial import cKDTree

    from tz_gnn.geo_refine_train import make_sequence
    from tz_gnn.stream_windows import training_dataset

    n = make_sequence(0, GeoTrainConfig(), training_dataset(), tmp_path / "s.npz")
    z = np.load(tmp_path / "s.npz")
    assert n > 50 and z["ref"].shape[0] == z["cur"].shape[0] == n
    on, off = [], []
    for r, c in zip(z["ref"], z["cur"]):
        r = r[np.linalg.norm(r, axis=1) < 0.04]
        if len(r) >= 10:
            on.append(np.median(cKDTree(c).query(r)[0]))
            off.append(np.median(cKDTree(c + np.float32([0.02, 0, 0])).query(r)[0]))
    assert np.median(on) < 0.004 and np.median(off) > 0.01


def test_the_correction_loss_is_zero_at_the_true_correction_and_its_gripper_flip():
    E = random_errors(8, GeoTrainConfig(), torch.Generator().manual_seed(0))
    Rt, tt = E[:, :3, :3].transpose(1, 2), -torch.einsum("bij,bj->bi", E[:, :3, :3].transpose(1, 2), E[:, :3, 3])
    F = torch.diag(torch.tensor([1.0, -1.0, -1.0]))
    assert correction_loss(Rt, tt, E).max() < 1e-8
    assert correction_loss(Rt @ F, tt, E).max() < 1e-8
    assert correction_loss(Rt, tt + 0.01, E).min() > 0.5  # 1 cm off on each axis
    assert torch.allclose(compose(E, Rt, tt), torch.eye(4).expand(8, 4, 4), atol=1e-5)


def test_training_crops_are_cut_around_the_perturbed_output_in_its_frame():
    gen = torch.Generator().manual_seed(0)
    cur = torch.rand(4, 2000, 3, generator=gen) * 0.3 - 0.15  # points around the truth, its frame
    E = random_errors(4, GeoTrainConfig(), gen)
    crops = crops_at(cur, E, gen)
    assert crops.shape == (4, POINTS, 3) and crops.norm(dim=-1).max() <= CUR_RADIUS + 1e-6
    back = torch.einsum("bij,bnj->bni", E[:, :3, :3], crops) + E[:, None, :3, 3]  # into the truth's frame
    assert (back[:, :, None] - cur[:, None]).abs().amax(-1).amin(-1).max() < 1e-5


def test_the_shipped_refiner_corrects_outputs_put_off_the_truth_on_rendered_frames(window):
    """Unseen primitives (tz_gnn.synth, not the training objects): outputs put 2-3 cm and 15-25 deg
    off their truth in the next frame come back nearer it through the tracker's own crop path."""
    frames, _ = as_frames(window)
    f0, f1 = window[0], window[1]
    on = np.nonzero(f0.grasp_obj > 0)[0][:24]
    G0 = make_pose(f0.grasp_R[on], f0.grasp_t[on])
    C = np.linalg.inv(f0.camera_pose) @ f1.camera_pose
    truth = np.stack([C @ f1.obj_poses[o] @ np.linalg.inv(f0.obj_poses[o]) @ g for g, o in zip(G0, f0.grasp_obj[on])])
    rng = np.random.default_rng(3)
    axis = rng.normal(size=(len(on), 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    from scipy.spatial.transform import Rotation

    E = make_pose(Rotation.from_rotvec(axis * np.deg2rad(rng.uniform(15, 25, (len(on), 1)))).as_matrix(),
                  rng.normal(size=(len(on), 3)) * 0.015)
    start = truth @ E
    aligner = ReferenceAligner(frames[0].points, G0[:, :3, 3], 0.06, 0.005, 0.015)
    crops = [crop_in_frame(np.asarray(s.points), g, 0.06 + 1e-6, POINTS, rng) if len(s.points) >= 10 else None
             for s, g in zip(aligner.sources, G0)]
    pts = aligner.surroundings(frames[1].points @ C[:3, :3].T + C[:3, 3])
    out = GeometricRefinement(_shipped_refiner(), crops, 3, "cpu")(pts, np.arange(len(on)), start, seed=0)

    def err(P):
        dt = np.linalg.norm(P[:, :3, 3] - truth[:, :3, 3], axis=1)
        dr = np.rad2deg(grasp_rotation_distance(P[:, :3, :3], truth[:, :3, :3]))
        return dt, dr

    (t0, r0), (t1, r1) = err(start), err(out)
    assert np.median(t1) < 0.7 * np.median(t0)
    assert np.median(r1) < np.median(r0)


def test_a_reference_crops_descriptors_computed_once_give_the_refiners_answer_bit_for_bit():
    """The tracker encodes each target's (fixed) reference crop once per sequence; the correction
    from those descriptors must be exactly the one the refiner computes from the crops."""
    net, rng = _shipped_refiner(), np.random.default_rng(0)
    ref = torch.as_tensor(rng.normal(0, 0.02, (3, POINTS, 3)), dtype=torch.float32)
    cur = torch.as_tensor(rng.normal(0, 0.02, (3, POINTS, 3)), dtype=torch.float32)
    with torch.inference_mode():
        whole = net(ref, cur)[:2]
        codes = torch.stack([net.encoder(r[None])[0] for r in ref])
        cached = net(ref, cur, codes)[:2]
    assert all(torch.equal(a, b) for a, b in zip(whole, cached))


@pytest.mark.parametrize("pipeline", ["pick", "hybrid"])
def test_the_geometric_refiner_runs_in_both_pipelines_and_moves_their_outputs(window, pipeline):
    frames, dets = as_frames(window)
    targets = dets[0].grasps[np.arange(5)].with_columns(track_ids=np.arange(10, 15))
    outs = {}
    for refine in (False, True):
        trk = GnnTracker(TrackerConfig(pipeline=pipeline, refine=refine).with_options(
            {"pick.lost_threshold": -1e9, "refiner.kind": "geometry"}))
        trk.reset(frames[0], dets[0], targets)
        outs[refine] = trk.update(frames[1], dets[1])
    assert len(outs[True]) and outs[True].track_ids.tolist() == outs[False].track_ids.tolist()
    assert not np.allclose(outs[True].translations, outs[False].translations)
    R = outs[True].rotation_matrices
    assert np.allclose(np.einsum("nji,njk->nik", R, R), np.eye(3), atol=1e-6)


def test_a_missing_geometric_refiner_names_its_key_and_file(tmp_path):
    with pytest.raises(CheckpointError, match=r"refiner\.geometry_checkpoint.*none\.pt"):
        GnnTracker(TrackerConfig(pipeline="pick").with_options(
            {"refiner.kind": "geometry", "refiner.geometry_checkpoint": str(tmp_path / "none.pt")}))


def test_training_without_samples_names_the_missing_file_and_the_command(tmp_path, monkeypatch):
    from tracking_zoo.errors import InputError
    from tz_gnn.geo_refine_train import train

    monkeypatch.setenv("TRACKING_ZOO_DATA", str(tmp_path))
    with pytest.raises(InputError, match=r"seq_000000\.npz.*--make"):
        train(GeoTrainConfig(out=str(tmp_path / "ckpt" / "r.pt"), sequences=1, val_sequences=1))
    assert not (tmp_path / "ckpt").exists()
