"""ManiSkill task ``TZMovingGrasp-v1``: a Panda with a wrist camera and moving objects on a table.

**Task description.** Grasp one of the objects on the table and lift it while the objects move.
The scene (which objects, their convex parts and visual meshes, see :mod:`.assets`) is given to
``gym.make(..., scene_objects=[...])`` and can be changed between episodes by setting
``env.unwrapped.scene_objects`` and resetting with ``options={"reconfigure": True}``.

**Randomizations.** Each reset takes ``options = {"motion": TrayMotion.to_dict(), "offsets":
[[dx, dy, dyaw], ...]}``: the objects' places on a virtual tray and the tray's smooth planar
motion (see :mod:`.motion`; the caller samples it from its seed).

**Motion** (``motion_mode``). ``physics`` (the default): the objects are dynamic rigid bodies
under gravity standing on a kinematic tray, a thin box larger than the workspace crop (0.9 m against 0.6 m) that
every physics sub-step moves to the trajectory's next pose (a kinematic target, so its contacts
see its velocity). Only friction carries the objects: they slip when the tray jerks, roll when
round, turn with it, and are lifted off it by the gripper while it moves on. ``held``: no tray;
while driven, every physics sub-step commands the objects' velocities (feed-forward along the
trajectory plus a proportional correction; gravity off and the height held at the resting
height, so the table's friction does not fight the commanded velocity). :meth:`release` stops
the driving and turns gravity back on: from then on an object moves only by contact.

**Success conditions.** Not decided here: the closed loop (:mod:`.loop`) judges a lift.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sapien
import torch
from mani_skill.envs.sapien_env import BaseEnv
from mani_skill.utils.registration import register_env
from mani_skill.utils.scene_builder.table import TableSceneBuilder
from mani_skill.utils.structs.pose import Pose
from scipy.spatial.transform import Rotation

from tracking_zoo.geometry import make_pose

from .motion import TrayMotion

ENV_ID = "TZMovingGrasp-v1"
ROBOT_BASE = (-0.615, 0.0, 0.0)
#: Proportional gains of the object drive (1/s), ``held`` mode.
KP_POS = 20.0
KP_YAW = 20.0
MOTION_MODES = ("physics", "held")
#: The tray of ``physics`` mode: side (m; nearly all of the 0.6 m workspace crop, however it turns) and thickness (m).
TRAY_SIZE = 0.9
TRAY_THICKNESS = 0.01
#: Start pose of the arm: the hand straight down 0.4 m above the table centre, where the loop's
#: ready pose is (ManiSkill's rest pose holds the hand at 0.17 m, inside a tall object).
START_QPOS = (0.0, 0.15, 0.0, -1.7, 0.0, 1.85, np.pi / 4, 0.04, 0.04)


@register_env(ENV_ID, max_episode_steps=1_000_000)
class MovingGraspEnv(BaseEnv):
    """The moving-object grasping task (see the module docstring)."""

    SUPPORTED_ROBOTS = ["panda_wristcam"]

    def __init__(self, *args: Any, scene_objects: list | tuple = (), robot_uids: str = "panda_wristcam",
                 object_density: float = 500.0, object_friction: float = 1.0, motion_mode: str = "physics",
                 tray_friction: float = 0.6, **kwargs: Any) -> None:
        if motion_mode not in MOTION_MODES:
            raise ValueError(f"motion_mode must be one of {MOTION_MODES}, got {motion_mode!r}")
        self.motion_mode = motion_mode
        self.tray_friction = float(tray_friction)
        self.tray = None
        self.scene_objects = [dict(o) for o in scene_objects]
        self.object_density = float(object_density)
        self.object_friction = float(object_friction)
        self.objects: list = []
        self.motion: TrayMotion | None = None
        self.offsets = np.zeros((0, 3))
        self.rest_z = np.zeros(0)
        self.sim_time = 0.0
        self.driving = False
        super().__init__(*args, robot_uids=robot_uids, **kwargs)

    # -- scene ---------------------------------------------------------------------------
    def _load_agent(self, options: dict) -> None:
        super()._load_agent(options, sapien.Pose(p=list(ROBOT_BASE)))

    def _load_scene(self, options: dict) -> None:
        self.table_scene = TableSceneBuilder(self, robot_init_qpos_noise=0.0)
        self.table_scene.build()
        material = sapien.physx.PhysxMaterial(self.object_friction, self.object_friction, 0.0)
        self.tray = None
        if self.motion_mode == "physics":
            half = [TRAY_SIZE / 2, TRAY_SIZE / 2, TRAY_THICKNESS / 2]
            builder = self.scene.create_actor_builder()
            builder.add_box_collision(half_size=half, material=sapien.physx.PhysxMaterial(self.tray_friction, self.tray_friction, 0.0))
            builder.add_box_visual(half_size=half, material=sapien.render.RenderMaterial(base_color=[0.55, 0.58, 0.62, 1.0]))
            builder.initial_pose = sapien.Pose(p=[0.0, 0.0, TRAY_THICKNESS / 2])
            self.tray = builder.build_kinematic(name="tray")
        self.objects = []
        for i, spec in enumerate(self.scene_objects):
            builder = self.scene.create_actor_builder()
            for part in spec["collisions"]:
                builder.add_convex_collision_from_file(part, material=material, density=self.object_density)
            # The minimal shader ignores vertex colours: one material per quantised texture colour.
            for part, rgb in zip(spec["visual_parts"], spec["part_colors"]):
                builder.add_visual_from_file(part, material=sapien.render.RenderMaterial(base_color=[*rgb, 1.0]))
            builder.initial_pose = sapien.Pose(p=[0.3 * i, 1.0, 0.1])
            actor = builder.build(name=spec["name"])
            shapes = actor._bodies[0].collision_shapes
            if len(shapes) != len(spec["collisions"]):
                # ManiSkill skips a shape that fails to load without saying so.
                raise RuntimeError(f"object '{spec['name']}': {len(shapes)} of {len(spec['collisions'])} collision parts loaded")
            self.objects.append(actor)

    def _initialize_episode(self, env_idx: torch.Tensor, options: dict) -> None:
        self.table_scene.initialize(env_idx)
        self.agent.reset(torch.tensor([START_QPOS], dtype=torch.float32))
        n = len(self.objects)
        self.motion = TrayMotion.from_dict(options["motion"]) if "motion" in options else None
        self.offsets = np.asarray(options.get("offsets", np.zeros((n, 3))), dtype=np.float64).reshape(n, 3)
        # Object frames sit on their base: the support's top (table or tray) plus 1 mm.
        self.rest_z = np.full(n, self.support_top() + 1e-3)
        self.sim_time = 0.0
        physics = self.motion_mode == "physics"
        if self.tray is not None:
            self.tray.set_pose(self._tray_pose(0.0))
        for i, actor in enumerate(self.objects):
            x, y, yaw = self._reference(i)[0]
            actor.set_pose(Pose.create_from_pq(torch.tensor([[x, y, self.rest_z[i]]]), torch.tensor([_yaw_quat(yaw)])))
            actor.set_linear_velocity(torch.zeros(1, 3))
            actor.set_angular_velocity(torch.zeros(1, 3))
            for body in actor._bodies:
                body.disable_gravity = not physics
        self.driving = self.motion is not None and not physics

    def _reference(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        if self.motion is None:
            return np.array([0.0, 0.0, 0.0]), np.zeros(3)
        return self.motion.object_pose(self.sim_time, self.offsets[i]), self.motion.object_velocity(self.sim_time, self.offsets[i])

    def support_top(self) -> float:
        """Height (m, world) of the surface the objects stand on: the tray's top, or the table's."""
        return TRAY_THICKNESS if self.motion_mode == "physics" else 0.0

    def _tray_pose(self, t: float) -> sapien.Pose:
        x, y, yaw = self.motion.pose(t) if self.motion is not None else (0.0, 0.0, 0.0)
        return sapien.Pose(p=[float(x), float(y), TRAY_THICKNESS / 2], q=_yaw_quat(float(yaw)))

    # -- driving -------------------------------------------------------------------------
    def _before_simulation_step(self) -> None:
        if self.tray is not None:
            # Where the tray is at the end of this sub-step; physx gives it the velocity to get there.
            self.tray._bodies[0].set_kinematic_target(self._tray_pose(self.sim_time + 1.0 / self.sim_freq))
            return
        if not self.driving:
            return
        for i, actor in enumerate(self.objects):
            ref, vref = self._reference(i)
            p = actor.pose.p[0].numpy()
            yaw = _quat_yaw(actor.pose.q[0].numpy())
            v = vref[:2] + KP_POS * (ref[:2] - p[:2])
            vz = KP_POS * (self.rest_z[i] - p[2])
            wz = vref[2] + KP_YAW * _wrap(ref[2] - yaw)
            actor.set_linear_velocity(torch.tensor([[v[0], v[1], vz]], dtype=torch.float32))
            actor.set_angular_velocity(torch.tensor([[0.0, 0.0, wz]], dtype=torch.float32))

    def _after_simulation_step(self) -> None:
        self.sim_time += 1.0 / self.sim_freq

    def release(self) -> None:
        """``held`` mode: stop driving the objects and give them gravity (called when the gripper
        closes). ``physics`` mode: nothing changes, the tray moves on."""
        if not self.driving:
            return
        self.driving = False
        for actor in self.objects:
            actor.set_linear_velocity(torch.zeros(1, 3))
            actor.set_angular_velocity(torch.zeros(1, 3))
            for body in actor._bodies:
                body.disable_gravity = False

    # -- stepping without rendering ------------------------------------------------------
    def advance(self, action: np.ndarray | None, steps: int = 1) -> None:
        """Run ``steps`` control steps with one action (7,) and no observation (no rendering)."""
        for _ in range(steps):
            self._step_action(action)
            self._elapsed_steps += 1

    def observe(self) -> dict:
        """The point-cloud observation now (renders the wrist camera)."""
        return self.get_obs(unflattened=True)

    # -- ground truth for the judge (never for the tracker) -------------------------------
    def object_poses(self) -> np.ndarray:
        """(K, 4, 4) world poses of the scene's objects."""
        from .frames import sapien_pose_to_matrix

        return np.stack([sapien_pose_to_matrix(a.pose.p[0].numpy(), a.pose.q[0].numpy()) for a in self.objects]) if self.objects else np.zeros((0, 4, 4))

    def support_pose(self) -> np.ndarray:
        """(4, 4) world pose of what carries the objects now: the tray (``physics``) or the virtual
        tray the driven objects follow (``held``; identity when nothing moves)."""
        x, y, yaw = self.motion.pose(self.sim_time) if self.motion is not None else (0.0, 0.0, 0.0)
        return make_pose(Rotation.from_euler("z", yaw).as_matrix(), np.array([x, y, self.support_top()]))

    def object_seg_ids(self) -> list[int]:
        """Segmentation id of each object, in ``scene_objects`` order."""
        return [int(a.per_scene_id[0]) for a in self.objects]

    def robot_seg_ids(self) -> list[int]:
        """Segmentation ids of the robot's links (filtered out of the clouds: known self-geometry)."""
        return [int(link.per_scene_id[0]) for link in self.agent.robot.get_links()]

    def is_grasping(self, i: int) -> bool:
        """Whether both fingers hold object i (ManiSkill's contact-force test)."""
        return bool(self.agent.is_grasping(self.objects[i])[0])

    def evaluate(self) -> dict:
        return {}

    def compute_dense_reward(self, obs: Any, action: Any, info: dict) -> torch.Tensor:
        return torch.zeros(self.num_envs)

    def compute_normalized_dense_reward(self, obs: Any, action: Any, info: dict) -> torch.Tensor:
        return torch.zeros(self.num_envs)


def _yaw_quat(yaw: float) -> list[float]:
    return [float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2))]


def _quat_yaw(q: np.ndarray) -> float:
    w, x, y, z = (float(v) for v in q)
    return float(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def _wrap(a: float) -> float:
    return float((a + np.pi) % (2 * np.pi) - np.pi)
