"""The graspnet <-> Panda TCP conversion (the one place it happens)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tracking_zoo.conventions import GRIPPER_FLIP
from tracking_zoo.geometry import make_pose, rotation_angle
from tz_maniskill import frames


def _grasp(approach, closing, t=(0.1, -0.05, 0.03)):
    a = np.asarray(approach, float) / np.linalg.norm(approach)
    c = np.asarray(closing, float)
    c = c - a * (a @ c)
    c /= np.linalg.norm(c)
    return make_pose(np.stack([a, c, np.cross(a, c)], axis=1), np.asarray(t))


def test_tcp_z_is_the_approach_and_y_the_closing_axis():
    g = _grasp([0.2, 0.1, -1.0], [1.0, 0.0, 0.0])
    tcp = frames.grasp_to_tcp(g, depth=0.02)
    np.testing.assert_allclose(tcp[:3, 2], g[:3, 0], atol=1e-12)
    np.testing.assert_allclose(tcp[:3, 1], g[:3, 1], atol=1e-12)
    assert np.isclose(np.linalg.det(tcp[:3, :3]), 1.0)
    # The TCP sits depth - TCP_BEHIND_TIPS beyond the grasp centre along the approach.
    np.testing.assert_allclose(tcp[:3, 3], g[:3, 3] + (0.02 - frames.TCP_BEHIND_TIPS) * g[:3, 0], atol=1e-12)


def test_top_down_grasp_matches_maniskill_build_grasp_pose():
    # Panda.build_grasp_pose(approaching, closing, center) stacks [closing x approaching, closing, approaching].
    approach, closing = np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0])
    tcp = frames.grasp_to_tcp(_grasp(approach, closing), depth=frames.TCP_BEHIND_TIPS)
    expected = np.stack([np.cross(closing, approach), closing, approach], axis=1)
    np.testing.assert_allclose(tcp[:3, :3], expected, atol=1e-12)


def test_round_trip_and_flip_choice():
    g = _grasp([0.0, 0.3, -1.0], [0.0, 1.0, 0.2])
    tcp = frames.grasp_to_tcp(g, depth=0.03)
    np.testing.assert_allclose(frames.tcp_to_grasp(tcp, 0.03), g, atol=1e-12)
    # With a reference near the flipped TCP rotation, the flip is chosen: same approach, closing reversed.
    flipped_ref = (g[:3, :3] @ GRIPPER_FLIP) @ frames.GRASP_TO_TCP
    tcp_f = frames.grasp_to_tcp(g, depth=0.03, reference_rotation=flipped_ref)
    np.testing.assert_allclose(tcp_f[:3, 2], g[:3, 0], atol=1e-12)
    np.testing.assert_allclose(tcp_f[:3, 1], -g[:3, 1], atol=1e-12)
    assert rotation_angle(tcp_f[:3, :3].T @ flipped_ref) < 1e-6


def test_retreat_moves_back_along_the_approach():
    tcp = frames.grasp_to_tcp(_grasp([0.0, 0.0, -1.0], [1.0, 0.0, 0.0]), depth=0.02)
    pre = frames.retreat(tcp, 0.02)
    np.testing.assert_allclose(pre[:3, 3] - tcp[:3, 3], [0.0, 0.0, 0.02], atol=1e-12)  # "2 cm higher"
    np.testing.assert_allclose(pre[:3, :3], tcp[:3, :3])


def test_pose_errors_ignore_the_gripper_flip():
    tcp = frames.grasp_to_tcp(_grasp([0.0, 0.0, -1.0], [1.0, 0.0, 0.0]), depth=0.02)
    other = tcp.copy()
    other[:3, :3] = tcp[:3, :3] @ np.diag([-1.0, -1.0, 1.0])
    other[:3, 3] += [0.006, 0.008, 0.03]
    xy, d, rot = frames.pose_errors(tcp, other)
    assert xy == pytest.approx(0.01)
    assert d == pytest.approx(np.sqrt(0.01**2 + 0.03**2))
    assert rot == pytest.approx(0.0, abs=1e-7)
    turned = tcp.copy()
    turned[:3, :3] = tcp[:3, :3] @ Rotation.from_euler("z", 20, degrees=True).as_matrix()
    assert np.rad2deg(frames.pose_errors(tcp, turned)[2]) == pytest.approx(20.0)


def test_pd_ee_action_uses_intrinsic_xyz_euler():
    R = Rotation.from_euler("xyz", [0.3, -0.2, 1.1]).as_matrix()
    action = frames.matrix_to_pd_ee_action(make_pose(R, [0.4, 0.1, 0.2]), gripper=-1.0)
    assert action.shape == (7,) and action.dtype == np.float32
    assert action[6] == -1.0
    # The controller turns the angles back with euler_angles_to_matrix(angles, "XYZ") = Rx @ Ry @ Rz.
    ax, ay, az = action[3:6].astype(float)
    Rx = Rotation.from_euler("x", ax).as_matrix()
    Ry = Rotation.from_euler("y", ay).as_matrix()
    Rz = Rotation.from_euler("z", az).as_matrix()
    np.testing.assert_allclose(Rx @ Ry @ Rz, R, atol=1e-6)


@pytest.mark.slow
def test_the_finger_tips_lie_where_the_conversion_puts_them_on_the_simulated_panda(data_root):
    # The depth convention (the tips TCP_BEHIND_TIPS beyond the TCP along the approach) against the
    # Panda's own collision boxes (the rubber tips, each finger's last box), upright and tilted by 40 deg.
    pytest.importorskip("mani_skill")
    from tz_maniskill import ManiSkillExecutor, assets
    from tz_maniskill.arm import Arm
    from tz_maniskill.motion import sample_motion
    from tz_maniskill.runner import make_env

    cfg = ManiSkillExecutor.Config(motion="physics")
    env = make_env(cfg, [dict(assets.prepare(assets.primitive_models()[2]).__dict__)], render=False)
    try:
        still = sample_motion(np.random.default_rng(0), (0.0, 0.0), 0.0, 0.0, 0.0)
        env.reset(seed=0, options=dict(motion=still.to_dict(), offsets=[[0.3, 0.3, 0.0]]))
        u = env.unwrapped
        arm = Arm(u, cfg)
        ready = arm.go_ready()
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)

        def tip_corners() -> np.ndarray:
            out = []
            for link in (u.agent.finger1_link, u.agent.finger2_link):
                comp = link._objs[0]
                box = comp.collision_shapes[-1]  # the rubber tip
                pose = (comp.entity_pose * box.local_pose).to_transformation_matrix()
                out.append((signs * np.asarray(box.half_size)) @ pose[:3, :3].T + pose[:3, 3])
            return np.concatenate(out)

        for tilt in (0.0, 40.0):
            goal = ready.copy()
            goal[:3, :3] = Rotation.from_euler("x", tilt, degrees=True).as_matrix() @ ready[:3, :3]
            goal[2, 3] = 0.25
            arm.move_to(goal, 1.0)
            arm.advance(0.5)
            tcp, corners = arm.tcp(), tip_corners()
            along = (corners - tcp[:3, 3]) @ tcp[:3, 2]
            assert along.max() == pytest.approx(frames.TCP_BEHIND_TIPS, abs=1e-3), tilt
    finally:
        env.close()
