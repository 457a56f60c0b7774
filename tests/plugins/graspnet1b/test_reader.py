"""graspnet1b on a tiny fixture written in GraspNet-1Billion's layout, keys and dtypes."""

from __future__ import annotations

import numpy as np
import pytest

from tracking_zoo.errors import DataError
from tracking_zoo.geometry import invert_pose

W, H = 96, 72
SCENE = 100
VIEWS = 3
OBJ_IDS = [0, 1, 2]  # 0-based GraspNet object ids; cls_indexes and label values are id + 1
PLACES = [(-0.06, -0.03), (0.05, -0.04), (0.0, 0.06)]
P, V, A, D = 3, 300, 12, 4


class _Grey:
    def __init__(self, mesh):
        self.mesh = mesh

    def colors_at(self, faces, bary):
        return np.full((len(faces), 3), 0.6, np.float32)


def _box():
    import trimesh

    box = trimesh.creation.box((0.04, 0.04, 0.06))
    box.apply_translation([0, 0, 0.03])
    return box


def write_fixture(root, views: int = VIEWS):
    """One scene (scene_0100, realsense, ``views`` views) with three boxes, labels and collision labels."""
    import scipy.io
    from PIL import Image

    from tz_moving_synth.camera import intrinsics, look_at
    from tz_moving_synth.render import Renderer

    cam_dir = root / "scenes" / f"scene_{SCENE:04d}" / "realsense"
    for sub in ("rgb", "depth", "label", "meta", "annotations"):
        (cam_dir / sub).mkdir(parents=True)
    K = intrinsics(W, H, 70.0)
    eyes = [np.array([0.25 * np.cos(a), 0.25 * np.sin(a), 0.45]) for a in np.linspace(0.2, 0.2 + 0.15 * (views - 1), views)]
    table_from_cam = [look_at(e, np.array([0.0, 0.0, 0.03])) for e in eyes]
    cam0_wrt_table = table_from_cam[0]
    camera_poses = np.tile(np.eye(4), (256, 1, 1))
    for i, T in enumerate(table_from_cam):
        camera_poses[i] = invert_pose(cam0_wrt_table) @ T
    np.save(cam_dir / "camK.npy", K)
    np.save(cam_dir / "camera_poses.npy", camera_poses.astype(np.float32))
    np.save(cam_dir / "cam0_wrt_table.npy", cam0_wrt_table.astype(np.float32))
    # the float32 files are what the reader sees: build the images from them
    table_from_cam = [np.load(cam_dir / "cam0_wrt_table.npy").astype(np.float64) @ np.load(cam_dir / "camera_poses.npy")[i].astype(np.float64)
                      for i in range(views)]
    world_obj = []
    for x, y in PLACES:
        T = np.eye(4)
        T[:2, 3] = (x, y)
        world_obj.append(T)
    mesh = _box()
    r = Renderer([_Grey(mesh)] * 3, [o + 1 for o in OBJ_IDS], K, W, H)
    for i in range(views):
        res = r.render(np.stack(world_obj), table_from_cam[i])
        depth_mm = np.where(np.isfinite(res.depth), np.round(res.depth * 1000), 0).astype(np.uint16)
        Image.fromarray(depth_mm).save(cam_dir / "depth" / f"{i:04d}.png")
        Image.fromarray(np.clip(res.ids, 0, 255).astype(np.uint8)).save(cam_dir / "label" / f"{i:04d}.png")
        Image.fromarray(r.image(res, table_from_cam[i])).save(cam_dir / "rgb" / f"{i:04d}.png")
        cam_from_obj = np.stack([invert_pose(table_from_cam[i]) @ T for T in world_obj])
        scipy.io.savemat(cam_dir / "meta" / f"{i:04d}.mat", {
            "poses": np.moveaxis(cam_from_obj[:, :3, :], 0, 2).astype(np.float32),
            "cls_indexes": np.array([[o + 1 for o in OBJ_IDS]], dtype=np.uint8),
            "intrinsic_matrix": K.astype(np.float64),
            "factor_depth": np.array([[1000]], dtype=np.uint16),
        })
        (cam_dir / "annotations" / f"{i:04d}.xml").write_text("<scene></scene>\n")
    (root / "grasp_label").mkdir()
    (root / "collision_label" / f"scene_{SCENE:04d}").mkdir(parents=True)
    collisions = {}
    for k, obj in enumerate(OBJ_IDS):
        (root / "models" / f"{obj:03d}").mkdir(parents=True)
        mesh.export(root / "models" / f"{obj:03d}" / "nontextured.ply")
        points = np.array([[0.0, 0.0, 0.057], [0.004, 0.0, 0.057], [0.0, 0.004, 0.057]], np.float32)
        offsets = np.zeros((P, V, A, D, 3), np.float32)
        offsets[..., 0] = (np.arange(A) * np.pi / A)[None, None, :, None]
        offsets[..., 1] = (np.arange(1, D + 1) * 0.01)[None, None, None, :]
        offsets[..., 2] = 0.05
        scores = np.full((P, V, A, D), -1.0, np.float32)
        scores[:, V - 1, :, 1] = 0.2  # approach straight down (the last template view points up)
        scores[:, V - 2, :, 1] = 1.0  # feasible only for mu = 1.0: above the 0.4 threshold
        coll = np.zeros((P, V, A, D), bool)
        if k % 2 == 0:  # half of the good ones collide: the upper angles for objects 0 and 2, the lower for 1
            coll[:, V - 1, A // 2:, 1] = True
        else:
            coll[:, V - 1, : A // 2, 1] = True
        np.savez(root / "grasp_label" / f"{obj:03d}_labels.npz", points=points, offsets=offsets, scores=scores)
        collisions[f"arr_{k}"] = coll
    # GraspNet orders collision arrays as object_id_list.txt; list the objects in another order than
    # the meta files to check that the reader follows the list
    listed = [2, 0, 1]
    (root / "scenes" / f"scene_{SCENE:04d}" / "object_id_list.txt").write_text("\n".join(f"{o}" for o in listed) + "\n")
    np.savez(root / "collision_label" / f"scene_{SCENE:04d}" / "collision_labels.npz",
             **{f"arr_{listed.index(o)}": collisions[f"arr_{OBJ_IDS.index(o)}"] for o in OBJ_IDS})
    return root


@pytest.fixture(scope="module")
def fixture_root(tmp_path_factory):
    return write_fixture(tmp_path_factory.mktemp("graspnet"))


def _dataset(root, **kw):
    from tz_graspnet1b import Config, GraspNet1BDataset

    kw = {"layout": "scenes", "references": "labels", "frames": VIEWS, "num_references": 3} | kw
    cfg = Config(root=str(root), num_points=2000, splits={"seen": [SCENE, SCENE]}, **kw)
    return GraspNet1BDataset(cfg)


def test_round_trip(fixture_root):
    from tz_graspnet1b.reader import viewpoint_to_matrix

    ds = _dataset(fixture_root)
    assert ds.prepare("seen") == fixture_root
    (seq,) = ds.sequences("seen")
    assert seq.name == "scene_0100_realsense" and seq.num_frames == VIEWS
    frames = list(seq.frames())
    truth = seq.truth()
    assert [f.points.shape for f in frames] == [(2000, 3)] * VIEWS
    assert frames[0].image_size == (W, H)
    refs = seq.references
    assert len(refs) == 3 and sorted(refs.object_ids) == [1, 2, 3]  # one per object: spread, 3 cm apart
    assert np.all(np.isclose(refs.scores, 1.1 - 0.2))  # only mu = 0.2 entries pass mu <= 0.4
    first = truth.frames[0]
    assert first.presence.all()
    # each reference, in its object's frame, is a label entry: view V-1, depth index 1, an angle that
    # is collision-free for that object (so the collision arrays were matched to the right objects)
    up = np.array([0, 0, 1.0])
    for k, oid in enumerate(refs.object_ids):
        G = invert_pose(first.pose_of(oid)) @ refs.poses[k]
        assert G[:3, 0] @ -up > 0.99  # approach straight down
        free = np.arange(A // 2) if (int(oid) - 1) % 2 == 0 else np.arange(A // 2, A)
        angles = free * np.pi / A
        from tz_graspnet1b.reader import fibonacci_views

        view = fibonacci_views(V)[V - 1]
        Rs = viewpoint_to_matrix(np.tile(-view, (len(angles), 1)), angles)
        assert np.min(np.abs(Rs - G[:3, :3]).reshape(len(angles), -1).max(1)) < 1e-5
        assert np.isclose(refs.depths[k], 0.02) and np.isclose(refs.widths[k], 0.05)
    # the objects are static, the camera moves: targets are fixed in the table frame
    for j, (f, ft) in enumerate(zip(frames, truth.frames)):
        assert np.allclose(f.camera_pose @ ft.targets.poses, frames[0].camera_pose @ first.targets.poses, atol=1e-5)
        # object points lie on the boxes: 1 mm depth steps, and half a pixel (~4 mm here) because the
        # fixture renders through pixel centres while graspnetAPI back-projects integer pixel coordinates
        for oid in ft.object_ids:
            pts = f.points[ft.point_object_ids == oid]
            local = (pts - ft.pose_of(oid)[:3, 3]) @ ft.pose_of(oid)[:3, :3]
            assert len(local) > 10
            assert np.all(np.abs(local[:, :2]) <= 0.02 + 0.008) and np.all(local[:, 2] <= 0.06 + 0.008)
    assert set(truth.objects) == {1, 2, 3}


def test_missing_and_corrupt_files(fixture_root, tmp_path):
    import shutil

    with pytest.raises(DataError, match="does not exist"):
        _dataset(tmp_path / "nowhere").prepare("seen")
    root = tmp_path / "copy"
    shutil.copytree(fixture_root, root)
    cam = root / "scenes" / "scene_0100" / "realsense"
    (cam / "depth" / "0001.png").write_bytes(b"not a png")
    (seq,) = _dataset(root).sequences("seen")
    with pytest.raises(DataError, match=r"depth/0001.png: cannot read image"):
        list(seq.frames())
    np.savez(root / "grasp_label" / "001_labels.npz", points=np.zeros((1, 3), np.float32))
    (seq,) = _dataset(root).sequences("seen")
    with pytest.raises(DataError, match=r"001_labels.npz: key 'offsets' is missing"):
        seq.references
    (cam / "meta" / "0000.mat").unlink()
    with pytest.raises(DataError, match=r"meta/0000.mat: missing"):
        _dataset(root).prepare("seen")


@pytest.fixture(scope="module")
def published_root(tmp_path_factory):
    return write_fixture(tmp_path_factory.mktemp("graspnet-published"), views=23)  # views 0..22: k = 0, 1


def test_published_layout_and_reference_recipe(published_root):
    from scipy.spatial import cKDTree

    from tracking_zoo.eval.published import published_presence

    ds = _dataset(published_root, layout="published", references="published", sequences_per_scene=2, num_references=10)
    seqs = ds.sequences("seen")
    assert [s.name for s in seqs] == ["scene_0100_realsense_0001", "scene_0100_realsense_0016"]
    assert [s.views for s in seqs] == [list(range(1, 8)), list(range(16, 23))]
    for seq in seqs:
        refs, truth = seq.references, seq.truth()
        assert len(refs) == 10 and list(refs.track_ids) == list(range(10))
        mu = 1.1 - refs.scores
        assert np.all((mu > 0) & (mu <= 1.2 + 1e-6)) and 1.0 in np.round(mu, 6)  # mu up to 1.2 passes
        assert np.all(np.diff(mu) <= 1e-9)  # the published descending sort of mu
        first = next(iter(seq.frames()))
        assert np.all(cKDTree(first.points).query(refs.translations)[0] <= 0.01)  # on the observed cloud
        distinct = np.unique(refs.array, axis=0)
        repeats = len(refs) - len(distinct)
        assert repeats == 0 or np.all(refs.array[-repeats:] == refs.array[0])  # the best repeated
        dt = np.linalg.norm(distinct[:, None, 13:16] - distinct[None, :, 13:16], axis=-1)
        R = distinct[:, 4:13].reshape(-1, 3, 3)
        tr = np.einsum("aji,bjk->abik", R, R)
        flip = np.maximum(np.trace(tr, axis1=2, axis2=3), tr[..., 0, 0] - tr[..., 1, 1] - tr[..., 2, 2])
        same = (dt < 0.03) & (flip > 2 * np.cos(np.deg2rad(30)) + 1)
        assert not same[~np.eye(len(distinct), dtype=bool)].any()  # NMS-separated
        assert len(truth.frames) == 7
        assert all(published_presence(ft, truth.frames[0].targets.object_ids).all() for ft in truth.frames)


def test_published_layout_needs_its_views(fixture_root):
    with pytest.raises(DataError, match=r"0016.png: missing|0016.mat: missing"):
        _dataset(fixture_root, layout="published", sequences_per_scene=2).prepare("seen")
    from tracking_zoo.errors import ConfigError

    with pytest.raises(ConfigError, match="dataset.layout"):
        _dataset(fixture_root, layout="paper").prepare("seen")


def test_a_partial_copy_reads_the_scenes_present(fixture_root, tmp_path):
    import shutil

    from tz_graspnet1b import Config, GraspNet1BDataset

    from tracking_zoo.errors import DataWarning

    ds = GraspNet1BDataset(Config(root=str(fixture_root), layout="scenes", references="labels", frames=VIEWS,
                                  num_references=3, num_points=500, splits={"seen": [98, 101]}))
    with pytest.warns(DataWarning, match=r"3 of its 4 scenes are not in .*scenes 98-99, 101"):
        assert ds.prepare("seen") == fixture_root
        assert [s.name for s in ds.sequences("seen")] == ["scene_0100_realsense"]
    none = GraspNet1BDataset(Config(root=str(fixture_root), splits={"seen": [120, 121]}))
    with pytest.raises(DataError, match="none of its scenes"):
        none.prepare("seen")
    # camera_poses.npy may hold fewer than 256 poses, as long as it reaches the last view read
    root = tmp_path / "short"
    shutil.copytree(fixture_root, root)
    poses = root / "scenes" / "scene_0100" / "realsense" / "camera_poses.npy"
    np.save(poses, np.load(poses)[:VIEWS])
    (seq,) = _dataset(root).sequences("seen")
    assert len(list(seq.frames())) == VIEWS
    np.save(poses, np.load(poses)[: VIEWS - 1])
    (seq,) = _dataset(root).sequences("seen")
    with pytest.raises(DataError, match=rf"camera_poses.npy: shape \({VIEWS - 1}, 4, 4\), expected \(n, 4, 4\) with n >= {VIEWS}"):
        list(seq.frames())


def test_exported_rows_carry_graspnetapi_model_ids(fixture_root, tmp_path):
    """In memory a row's object id is the label index (model id + 1); outputs.npz carries the 0-based
    model id, as graspnetAPI's loadGrasp writes it."""
    from tracking_zoo.config import compose
    from tracking_zoo.experiment import execute
    from tracking_zoo.runs import RunDir

    (tmp_path / "gn.yaml").write_text(f"""
experiment: graspnet1b_export
mode: tracking
splits: [seen]
dataset: {{name: graspnet1b, root: '{fixture_root}', layout: scenes, references: labels, frames: {VIEWS},
          num_references: 3, num_points: 2000, splits: {{seen: [{SCENE}, {SCENE}]}}}}
detector: {{name: antipodal, num_grasps: 64}}
tracker: {{name: nearest}}
eval: {{bootstrap_samples: 10, record: false, export: true, detection_cache: false}}
""")
    run = RunDir.create("graspnet1b_export", path=tmp_path / "run")
    execute(compose(tmp_path / "gn.yaml", []), run)
    z = np.load(run.path / "outputs.npz")
    assert int(z["object_id_offset"]) == 1
    refs = z["output_grasp"][z["output_frame"] == 0]
    assert sorted(refs[:, 16].astype(int)) == OBJ_IDS  # the references' label indexes were 1, 2, 3
    assert set(z["truth_grasp"][:, 16].astype(int)) == set(OBJ_IDS)
