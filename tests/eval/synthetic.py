"""Small synthetic moving-object sequences for the evaluation and tracker tests.

A static camera looks down at a table (plane z = 0, world frame) carrying a few
rigid, asymmetric objects (two boxes each, sampled as surface points; only the
faces turned to the camera are observed). Objects translate and turn about z
frame by frame. Each object carries grasps from above; the references are the
grasps in frame 0. Built in a fraction of a second; no rendering.

Also: :class:`FakeDataset` (a registered ``Dataset``) and :class:`OracleDetector`
(a registered ``Detector`` that returns the moved targets plus noise and
distractors; test-only, it reads ground truth through :data:`ORACLE`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

import tracking_zoo as tz
from tracking_zoo.frames import Frame, FrameTruth, ObjectInfo, SequenceTruth, Symmetry
from tracking_zoo.geometry import invert_pose, make_pose, transform_points
from tracking_zoo.grasps import GraspGroup

K_CAM = np.array([[500.0, 0, 320], [0, 500.0, 180], [0, 0, 1]])

#: timestamp -> GraspGroup of the targets in that frame (test oracle only).
ORACLE: dict[float, GraspGroup] = {}


def look_at(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """World-from-camera pose (4, 4), OpenCV axes (z forward, y down), world z up."""
    z = target - eye
    z = z / np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x = x / np.linalg.norm(x)
    y = np.cross(z, x)
    return make_pose(np.stack([x, y, z], axis=1), eye)


def box_surface(dims: np.ndarray, center: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Grid points (N, 3) and outward normals (N, 3) on the surface of an axis-aligned box."""
    pts, nrm = [], []
    for axis in range(3):
        a, b = [i for i in range(3) if i != axis]
        ua = np.arange(-dims[a] / 2, dims[a] / 2 + 1e-9, spacing)
        ub = np.arange(-dims[b] / 2, dims[b] / 2 + 1e-9, spacing)
        A, B = np.meshgrid(ua, ub, indexing="ij")
        for sign in (-1.0, 1.0):
            p = np.zeros((A.size, 3))
            p[:, a], p[:, b], p[:, axis] = A.ravel(), B.ravel(), sign * dims[axis] / 2
            n = np.zeros_like(p)
            n[:, axis] = sign
            pts.append(p + center)
            nrm.append(n)
    return np.concatenate(pts), np.concatenate(nrm)


def l_shape(scale: float = 1.0, spacing: float = 0.004) -> tuple[np.ndarray, np.ndarray]:
    """An asymmetric object: a 8 x 5 x 4 cm box with a 3 x 3 x 3 cm block on one end."""
    p1, n1 = box_surface(np.array([0.08, 0.05, 0.04]) * scale, np.array([0, 0, 0.02]) * scale, spacing)
    p2, n2 = box_surface(np.array([0.03, 0.03, 0.03]) * scale, np.array([0.025, 0.0, 0.055]) * scale, spacing)
    return np.concatenate([p1, p2]), np.concatenate([n1, n2])


def grasp_from_above(center: np.ndarray, yaw: float, width: float = 0.07) -> np.ndarray:
    """Pose (4, 4) of a top-down grasp (approach -z world) closing along yaw + 90 deg."""
    approach = np.array([0.0, 0.0, -1.0])
    closing = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    R = np.stack([approach, closing, np.cross(approach, closing)], axis=1)
    return make_pose(R, center)


@dataclass
class SynthSequence:
    """A synthetic sequence (the ``tracking_zoo.Sequence`` protocol)."""

    name: str
    split: str
    _frames: list[Frame]
    _truth: SequenceTruth
    _refs: GraspGroup

    @property
    def num_frames(self) -> int:
        return len(self._frames)

    @property
    def references(self) -> GraspGroup:
        return self._refs

    def frames(self):
        yield from self._frames

    def truth(self) -> SequenceTruth:
        return self._truth


def make_sequence(
    name: str = "s0",
    split: str = "test",
    num_frames: int = 8,
    num_objects: int = 2,
    grasps_per_object: int = 2,
    speed: float = 0.01,
    turn_deg: float = 4.0,
    seed: int = 0,
    ts_offset: float = 0.0,
) -> SynthSequence:
    """Build one sequence; objects move ``speed`` m and turn ``turn_deg`` per frame."""
    rng = np.random.default_rng(seed)
    cam = look_at(np.array([0.0, -0.45, 0.55]), np.array([0.0, 0.0, 0.0]))
    cam_inv = invert_pose(cam)
    eye = cam[:3, 3]
    table = np.stack(np.meshgrid(np.arange(-0.25, 0.25, 0.008), np.arange(-0.25, 0.25, 0.008)), -1).reshape(-1, 2)
    table = np.concatenate([table, np.zeros((len(table), 1))], axis=1)
    local, normals = l_shape()
    starts = [np.array([-0.12 + 0.24 * i / max(num_objects - 1, 1), -0.05 + 0.03 * i, 0.0]) for i in range(num_objects)]
    yaw0 = rng.uniform(0, 2 * np.pi, num_objects)
    heading = rng.uniform(0, 2 * np.pi, num_objects)
    grasps_local = []
    for _ in range(num_objects):
        offs = np.linspace(-0.025, 0.025, grasps_per_object)
        grasps_local.append([grasp_from_above(np.array([o, 0.0, 0.035]), 0.0) for o in offs])
    objects = {i + 1: ObjectInfo(f"obj{i + 1}", local.astype(np.float32), np.zeros((0, 3), np.int64), Symmetry()) for i in range(num_objects)}

    frames, truths = [], []
    first_targets = None
    for j in range(num_frames):
        pts, cols, ids, poses = [table], [np.full((len(table), 3), 0.6)], [np.zeros(len(table), np.int64)], []
        target_poses, target_obj = [], []
        for i in range(num_objects):
            yaw = yaw0[i] + np.deg2rad(turn_deg) * j
            pos = starts[i] + speed * j * np.array([np.cos(heading[i]), np.sin(heading[i]), 0.0])
            T_world = make_pose(Rotation.from_euler("z", yaw).as_matrix(), pos)
            world_pts = transform_points(T_world, local)
            world_n = normals @ T_world[:3, :3].T
            facing = np.einsum("ij,ij->i", world_n, eye - world_pts) > 0
            pts.append(world_pts[facing])
            cols.append(np.tile([0.2 + 0.3 * i, 0.4, 0.8 - 0.3 * i], (int(facing.sum()), 1)))
            ids.append(np.full(int(facing.sum()), i + 1, np.int64))
            T_cam = cam_inv @ T_world
            poses.append(T_cam)
            for g in grasps_local[i]:
                target_poses.append(T_cam @ g)
                target_obj.append(i + 1)
        cloud = transform_points(cam_inv, np.concatenate(pts))
        frame = Frame(cloud.astype(np.float32), np.concatenate(cols), ts_offset + 0.1 * j, K_CAM, cam, index=j)
        targets = GraspGroup.from_parts(
            np.array(target_poses)[:, :3, :3], np.array(target_poses)[:, :3, 3],
            object_ids=np.array(target_obj), track_ids=np.arange(len(target_poses)),
        )
        if first_targets is None:
            first_targets = targets
        truths.append(
            FrameTruth(
                object_ids=np.arange(1, num_objects + 1), object_poses=np.array(poses),
                point_object_ids=np.concatenate(ids), targets=targets, presence=np.ones(len(targets), bool),
            )
        )
        frames.append(frame)
        ORACLE[frame.timestamp] = targets
    refs = first_targets.with_columns(object_ids=-1)
    return SynthSequence(name, split, frames, SequenceTruth(truths, objects), refs)


class FakeDataset(tz.Dataset):
    """Test dataset: splits ``test`` and ``val`` of synthetic sequences."""

    name = "fake_synth"

    @dataclass
    class Config:
        sequences: int = 2
        frames: int = 6
        speed: float = 0.01

    def splits(self) -> list[str]:
        return ["test", "val"]

    def prepare(self, split: str, progress: bool = True) -> Path:
        return Path(".")

    def sequences(self, split: str) -> list[SynthSequence]:
        off = 0.0 if split == "test" else 500.0
        return [
            make_sequence(f"{split}{i}", split, self.cfg.frames, speed=self.cfg.speed, seed=i, ts_offset=off + 100.0 * i)
            for i in range(self.cfg.sequences)
        ]


class OracleDetector(tz.Detector):
    """Test detector: the frame's targets (from :data:`ORACLE`) jittered, plus random distractors."""

    name = "fake_oracle"

    @dataclass
    class Config:
        num_grasps: int = 16
        noise_m: float = 0.003
        seed: int = 0

    def __init__(self, cfg):
        super().__init__(cfg)
        self.rng = np.random.default_rng(cfg.seed)

    def detect(self, frame: Frame) -> tz.Detections:
        targets = ORACLE[frame.timestamp]
        n_extra = max(self.cfg.num_grasps - len(targets), 0)
        t = np.concatenate([targets.translations + self.rng.normal(0, self.cfg.noise_m, targets.translations.shape),
                            frame.points[self.rng.integers(0, len(frame.points), n_extra)]])
        R = np.concatenate([targets.rotation_matrices, Rotation.random(n_extra, rng=self.rng).as_matrix().reshape(-1, 3, 3)])
        scores = self.rng.uniform(0.1, 1.0, len(t))
        g = GraspGroup.from_parts(R, t, scores=scores).sort_by_score()[: self.cfg.num_grasps]
        return tz.Detections(g)


class FakePlugins:
    """Hook implementations registering the fakes (``pm.register(FakePlugins())``)."""

    @tz.hookimpl
    def register_datasets(self, register):
        register(FakeDataset)

    @tz.hookimpl
    def register_detectors(self, register):
        register(OracleDetector)


__all__ = ["FakeDataset", "FakePlugins", "OracleDetector", "SynthSequence", "make_sequence", "ORACLE"]


def move_camera(seq: SynthSequence, step_m: float = 0.01, step_deg: float = 2.0) -> SynthSequence:
    """The same scene seen by a camera that moves by ``step_m`` / ``step_deg`` per frame."""
    frames, truths = [], []
    for j, (f, ft) in enumerate(zip(seq.frames(), seq.truth().frames)):
        D = make_pose(Rotation.from_euler("xy", [step_deg * j, -step_deg * j], degrees=True).as_matrix(),
                      np.array([step_m * j, 0.0, 0.0]))  # old-camera-from-new-camera
        Di = invert_pose(D)
        frames.append(Frame(transform_points(Di, f.points).astype(np.float32), f.colors, f.timestamp, f.intrinsics,
                            f.camera_pose @ D, index=f.index))
        targets = ft.targets.transform(Di)
        ORACLE[f.timestamp] = targets
        truths.append(FrameTruth(ft.object_ids, Di @ ft.object_poses, ft.point_object_ids, targets, ft.presence))
    refs = truths[0].targets.with_columns(object_ids=-1)
    return SynthSequence(seq.name, seq.split, frames, SequenceTruth(truths, seq.truth().objects), refs)


def without_object(seq: SynthSequence, object_id: int, from_frame: int) -> SynthSequence:
    """The sequence with one object's points removed from ``from_frame`` on (it left the view)."""
    frames, truths = [], []
    for j, (f, ft) in enumerate(zip(seq.frames(), seq.truth().frames)):
        keep = np.ones(len(f.points), bool) if j < from_frame else ft.point_object_ids != object_id
        frames.append(Frame(f.points[keep], f.colors[keep], f.timestamp, f.intrinsics, f.camera_pose, index=f.index))
        presence = ft.presence.copy() if j < from_frame else ft.targets.object_ids != object_id
        truths.append(FrameTruth(ft.object_ids, ft.object_poses, ft.point_object_ids[keep], ft.targets, presence))
    return SynthSequence(seq.name, seq.split, frames, SequenceTruth(truths, seq.truth().objects), seq.references)
