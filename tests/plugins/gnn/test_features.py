import numpy as np
import torch
from scipy.spatial.transform import Rotation

from tz_gnn.features import GraspFeatureNet, cylinder_crop, pose_vector


def _grasp():
    R = torch.tensor(Rotation.from_euler("xyz", [0.3, -0.5, 1.1]).as_matrix(), dtype=torch.float32)
    t = torch.tensor([0.1, -0.05, 0.6])
    return R, t


def test_cylinder_crop_keeps_the_cylinder_along_the_full_rotation():
    R, t = _grasp()
    local = torch.tensor([
        [0.03, 0.0, 0.0],    # inside, on the axis
        [-0.01, 0.03, 0.0],  # inside, behind the centre
        [0.05, 0.0, 0.045],  # inside, near the rim
        [0.07, 0.0, 0.0],    # beyond hmax = 6 cm
        [-0.03, 0.0, 0.0],   # before hmin = -2 cm
        [0.0, 0.04, 0.04],   # radius 5.7 cm > 5 cm
    ])
    xyz = (local @ R.T + t)[None]
    rgb = torch.arange(18, dtype=torch.float32).reshape(1, 6, 3) / 18
    loc, col, valid = cylinder_crop(xyz, rgb, R[None, None], t[None, None], samples=4)
    assert loc.shape == (1, 1, 4, 3) and col.shape == (1, 1, 4, 3) and valid.shape == (1, 1, 4)
    assert valid[0, 0].tolist() == [True, True, True, False]
    got = {tuple(np.round(p, 4)) for p in loc[0, 0][valid[0, 0]].numpy()}
    assert got == {tuple(np.round(p, 4)) for p in local[:3].numpy()}
    # the empty slot repeats the first (nearest) point, colours follow their points
    assert torch.allclose(loc[0, 0, 3], loc[0, 0, 0])
    i = int(np.argmin(np.linalg.norm(local[:3].numpy(), axis=1)))
    assert torch.allclose(col[0, 0, 0], rgb[0, i])


def test_pose_vector_is_t_then_rotation_row_major():
    R, t = _grasp()
    v = pose_vector(R[None], t[None])[0]
    assert v.shape == (12,)
    assert torch.allclose(v[3:], R.reshape(9))
    assert torch.allclose(v[:3] / v[:3].norm(), t / t.norm())


def test_feature_shapes_for_given_grasps_and_global_switch(tiny):
    torch.manual_seed(0)
    net = GraspFeatureNet(tiny.part_dim, tiny.model_dim, tiny.crop_samples)
    xyz = torch.rand(2, 300, 3) * 0.3 + torch.tensor([0, 0, 0.5])
    rgb = torch.rand(2, 300, 3)
    scene = net.encode(xyz, rgb)
    assert scene.seeds.shape[:2] == scene.seed_xyz.shape[:2] and scene.glob.shape == (2, tiny.part_dim)
    R = torch.tensor(Rotation.random(2 * 5, random_state=1).as_matrix(), dtype=torch.float32).reshape(2, 5, 3, 3)
    t = xyz[:, :5] + 0.01  # grasps that are not detections
    f = net(scene, xyz, rgb, R, t)
    assert f.shape == (2, 5, tiny.model_dim) and torch.isfinite(f).all()
    f0 = net(scene, xyz, rgb, R, t, use_global=False)
    assert not torch.allclose(f, f0)
    mask = net(scene, xyz, rgb, R, t, use_global=torch.tensor([1.0, 0.0]))
    assert torch.allclose(mask[0], f[0]) and torch.allclose(mask[1], f0[1])


def test_detector_feature_log_reads_the_signed_log_of_the_detectors_features(tiny):
    torch.manual_seed(0)
    raw = GraspFeatureNet(tiny.part_dim, tiny.model_dim, tiny.crop_samples, detector_feature_dim=4)
    logged = GraspFeatureNet(tiny.part_dim, tiny.model_dim, tiny.crop_samples, detector_feature_dim=4,
                             detector_feature_log=True)
    logged.load_state_dict(raw.state_dict())  # the option adds no weights
    xyz = torch.rand(1, 200, 3) * 0.3 + torch.tensor([0, 0, 0.5])
    rgb = torch.rand(1, 200, 3)
    R = torch.tensor(Rotation.random(3, random_state=2).as_matrix(), dtype=torch.float32)[None]
    t = xyz[:, :3]
    seeds = torch.tensor([[[3e5, -2.0, 0.0, 40.0], [1.0, 1e4, -7e5, 0.5], [0.0, 0.0, 0.0, 0.0]]])
    glob = torch.tensor([[1e6, 3.0, -1.0, 0.0]])
    want = raw(None, xyz, rgb, R, t, det_seeds=torch.sign(seeds) * torch.log1p(seeds.abs()),
               det_glob=torch.sign(glob) * torch.log1p(glob.abs()))
    got = logged(None, xyz, rgb, R, t, det_seeds=seeds, det_glob=glob)
    assert torch.allclose(got, want)
    assert not torch.allclose(raw(None, xyz, rgb, R, t, det_seeds=seeds, det_glob=glob), want)
