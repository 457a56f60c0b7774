"""ManiSkill task ``TZMovingGrasp-v1``: a Panda with a wrist camera and moving objects on a table.

**Task description.** Grasp one of the objects on the table and lift it while the objects move.
The scene (which objects, their convex parts and visual meshes, see :mod:`.assets`) is given to
``gym.make(..., scene_objects=[...])`` and can be changed between episodes by setting
``env.unwrapped.scene_objects`` and resetting with ``options={"reconfigure": True}``.

**Randomizations.** Each reset takes ``options = {"motion": TrayMotion.to_dict(), "offsets":
[[dx, dy, dyaw], ...], "crossing": Crossing.to_dict()}``: the objects' places on a virtual tray,
the tray's smooth planar motion and (optional) the objects' own motion on it, look-alikes
passing each other (see :mod:`.motion`; the caller samples them from its seed).

**Motion** (``motion_mode``). ``physics`` (the default): the objects are dynamic rigid bodies
under gravity standing on a kinematic tray, a thin box larger than the workspace crop (0.9 m against 0.6 m) that
every physics sub-step moves to the trajectory's next pose (a kinematic target, so its contacts
see its velocity). Only friction carries the objects: they slip when the tray jerks, roll when
round, turn with it, and are lifted off it by the gripper while it moves on. Objects that cross
on the tray (``crossing``) are pushed along their lanes besides: every sub-step commands their
horizontal velocity and yaw rate (feed-forward plus a proportional correction; gravity and the
vertical left to the physics), gliding on the tray without friction, until the gripper holds one,
lifts it or tips it; from then on it has its friction back and moves by friction and contact
alone, as the others do. ``held``: no tray;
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

from .motion import Crossing, TrayMotion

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
#: ``physics``: a crossing object stops being pushed once it is this high above its rest (m) or tipped this far (deg).
FREED_RISE_M = 0.01
FREED_TILT_DEG = 20.0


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
        self.crossing: Crossing | None = None
        self.pushed = np.zeros(0, dtype=bool)  # physics: crossing objects still pushed along their lanes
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
        self.materials = (material, sapien.physx.PhysxMaterial(0.0, 0.0, 0.0))  # (own, gliding while pushed)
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
        self.crossing = Crossing.from_dict(options["crossing"]) if options.get("crossing") else None
        if self.crossing is not None and len(self.crossing.amp) != n:
            raise ValueError(f"crossing: {len(self.crossing.amp)} objects for a scene of {n}")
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
        moving = self.crossing.moving() if self.crossing is not None and self.motion is not None else np.zeros(n, dtype=bool)
        self.pushed = moving & physics
        for i in range(n):
            self._set_gliding(i, bool(self.pushed[i]))

    def _reference(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """(world x, y, yaw, world vx, vy, yaw rate) where the scene's motion carries object ``i`` now."""
        if self.motion is None:
            return np.array([0.0, 0.0, 0.0]), np.zeros(3)
        t, off = self.sim_time, self.offsets[i]
        if self.crossing is None:
            return self.motion.object_pose(t, off), self.motion.object_velocity(t, off)
        off = off + self.crossing.shift(t)[i]
        yaw = self.motion.pose(t)[2]
        c, s = np.cos(yaw), np.sin(yaw)
        dx, dy, _ = self.crossing.rate(t)[i]
        v = self.motion.object_velocity(t, off) + np.array([c * dx - s * dy, s * dx + c * dy, 0.0])
        return self.motion.object_pose(t, off), v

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
            for i in np.nonzero(self.pushed)[0]:
                self._drive(int(i), hold_height=False)
            return
        if not self.driving:
            return
        for i in range(len(self.objects)):
            self._drive(i, hold_height=True)

    def _drive(self, i: int, hold_height: bool) -> None:
        """Command object ``i``'s velocity towards its reference: horizontally and about the vertical;
        ``hold_height``: its height too, at rest and level (``held``), else the physics keeps them."""
        actor = self.objects[i]
        ref, vref = self._reference(i)
        p = actor.pose.p[0].numpy()
        yaw = _quat_yaw(actor.pose.q[0].numpy())
        v = vref[:2] + KP_POS * (ref[:2] - p[:2])
        wz = vref[2] + KP_YAW * _wrap(ref[2] - yaw)
        if hold_height:
            vz, wxy = KP_POS * (self.rest_z[i] - p[2]), (0.0, 0.0)
        else:
            vz = float(actor.linear_velocity[0, 2])
            wxy = tuple(float(w) for w in actor.angular_velocity[0, :2])
        actor.set_linear_velocity(torch.tensor([[v[0], v[1], vz]], dtype=torch.float32))
        actor.set_angular_velocity(torch.tensor([[wxy[0], wxy[1], wz]], dtype=torch.float32))

    def _after_simulation_step(self) -> None:
        self.sim_time += 1.0 / self.sim_freq

    def _set_gliding(self, i: int, gliding: bool) -> None:
        """Object ``i``'s friction: none while it is pushed (so the drive alone moves it, with no
        drag from the tray to tip it or hold it back), its own once it moves by contact."""
        for shape in self.objects[i]._bodies[0].collision_shapes:
            shape.set_physical_material(self.materials[1 if gliding else 0])

    def _after_control_step(self) -> None:
        # A crossing object the gripper holds, has lifted or has tipped moves by contact alone from then on.
        for i in np.nonzero(self.pushed)[0]:
            pose = self.object_poses()[i]
            if (pose[2, 3] - self.rest_z[i] > FREED_RISE_M or pose[2, 2] < np.cos(np.deg2rad(FREED_TILT_DEG))
                    or self.is_grasping(int(i))):
                self.pushed[i] = False
                self._set_gliding(int(i), False)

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

    def object_velocities(self) -> np.ndarray:
        """(K, 3) world linear velocities (m/s) of the scene's objects."""
        return np.stack([a.linear_velocity[0].numpy() for a in self.objects]) if self.objects else np.zeros((0, 3))

    def support_pose(self, i: int | None = None) -> np.ndarray:
        """(4, 4) world pose of what carries the objects now: the tray (``physics``) or the virtual
        tray the driven objects follow (``held``; identity when nothing moves); with ``i``, of what
        carries object ``i``: the tray moved on by the object's crossing, where its lane has taken it."""
        x, y, yaw = self.motion.pose(self.sim_time) if self.motion is not None else (0.0, 0.0, 0.0)
        pose = make_pose(Rotation.from_euler("z", yaw).as_matrix(), np.array([x, y, self.support_top()]))
        if i is not None and self.crossing is not None:
            pose[:3, 3] += pose[:3, :3] @ self.crossing.shift(self.sim_time)[i]
        return pose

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
