"""The judge of an episode: ground truth (segmentation, object poses) for the outcome and its
measurements only, never shown to the detector or the tracker."""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np

from tracking_zoo.geometry import grasp_rotation_distance, invert_pose
from tracking_zoo.gripper import closing_region_mask
from tracking_zoo.grasps import GraspGroup

from . import frames
from .observation import Observation
from .stats import EpisodeStats

#: Points sampled on each object's collision shape to tell which object a grasp closes on.
SURFACE_POINTS = 3000


@lru_cache(maxsize=64)
def surface_points(parts: tuple[str, ...]) -> np.ndarray:
    """(SURFACE_POINTS, 3) points on the convex parts (mesh files ``parts``) of an object, its frame (seeded)."""
    import trimesh

    mesh = trimesh.util.concatenate([trimesh.load(f, force="mesh") for f in parts])
    pts, _ = trimesh.sample.sample_surface(mesh, SURFACE_POINTS, seed=0)
    return np.asarray(pts, dtype=np.float64)


class Judge:
    """Ground truth of one episode in ``env`` (the unwrapped MovingGraspEnv) for ``stats``.

    ``target`` is the index of the object under the first target grasp (-1: none), fixed by
    :meth:`fix_target`; ``names`` are the scene's object names.
    """

    def __init__(self, env: Any, names: list[str], stats: EpisodeStats) -> None:
        self.env, self.names, self.stats = env, names, stats
        self.obj_ids = env.object_seg_ids()
        self.shapes = [tuple(o["collisions"]) for o in getattr(env, "scene_objects", [])]
        self.target = -1
        self.start_on_support: np.ndarray | None = None
        self.target_in_object: np.ndarray | None = None
        self.on_target = False  # whether the last tracked grasp was on the target object

    def object_under(self, ob: Observation, grasp: GraspGroup) -> int:
        """Index of the object under ``grasp`` (majority in its closing region), -1 for none."""
        mask = closing_region_mask(ob.frame.points, grasp)[0]
        seg = ob.point_seg[mask]
        counts = [int(np.sum(seg == oid)) for oid in self.obj_ids]
        return int(np.argmax(counts)) if counts and max(counts) > 0 else -1

    def on_support(self, i: int) -> np.ndarray | None:
        """(4, 4) pose of object ``i`` in the frame of its support, None for no object."""
        if i < 0:
            return None
        return invert_pose(self.env.support_pose(i)) @ self.env.object_poses()[i]

    def slide(self, before: np.ndarray | None, i: int) -> float:
        """Distance (m) object ``i`` moved on its support since pose ``before`` (nan: none)."""
        now = self.on_support(i)
        return float("nan") if before is None or now is None else float(np.linalg.norm(now[:3, 3] - before[:3, 3]))

    def fix_target(self, ob: Observation, target: GraspGroup, ready_cam: np.ndarray) -> None:
        """The target object: the one under the first target grasp (one row, ready camera frame)
        in ``ob``; keeps where it stands on its support and the grasp in its frame."""
        self.target = self.object_under(ob, target)
        self.start_on_support = self.on_support(self.target)
        if self.target >= 0:
            self.target_in_object = invert_pose(self.env.object_poses()[self.target]) @ (ready_cam @ target.poses[0])
        self.stats.object = self.names[self.target] if self.target >= 0 else "none"
        self.on_target = self.target >= 0

    def count_switch(self, ob: Observation, tracked: GraspGroup) -> None:
        """Count an object switch when the newly tracked grasp has left the target object."""
        under = self.object_under(ob, tracked)
        if self.on_target and self.target >= 0 and under != self.target:
            self.stats.object_switches += 1
        self.on_target = under == self.target

    def object_closed_on(self, grasp_world: np.ndarray, width: float, depth: float) -> int:
        """Index of the object with most surface points (its mesh at its true pose now) between the
        fingers of the grasp ``grasp_world`` (4, 4, world) of ``width`` and ``depth``; -1 for none."""
        g = GraspGroup.from_parts(grasp_world[None, :3, :3], grasp_world[None, :3, 3], widths=width, depths=depth)
        poses = self.env.object_poses()
        counts = []
        for pose, parts in zip(poses, self.shapes):
            pts = surface_points(parts) @ pose[:3, :3].T + pose[:3, 3]
            counts.append(int(closing_region_mask(pts, g)[0].sum()))
        return int(np.argmax(counts)) if counts and max(counts) > 0 else -1

    def watch(self) -> None:
        """Note, into the stats, how near (centre to centre, m) another object has come to the target."""
        if self.target < 0 or len(self.obj_ids) < 2:
            return
        xy = self.env.object_poses()[:, :2, 3]
        d = np.delete(np.linalg.norm(xy - xy[self.target], axis=1), self.target)
        self.stats.neighbour_min_m = float(np.nanmin([self.stats.neighbour_min_m, d.min()]))

    def motion_error(self, velocity: np.ndarray) -> None:
        """As the approach starts: how far (m/s, horizontal) the estimated motion ``velocity`` (3,) is from the target's."""
        if self.target >= 0:
            true = self.env.object_velocities()[self.target]
            self.stats.vel_err_mps = float(np.linalg.norm(np.asarray(velocity)[:2] - true[:2]))

    def at_close(self, goal: np.ndarray, depth: float, width: float, at_approach: np.ndarray | None) -> np.ndarray | None:
        """As the fingers start closing on the TCP pose ``goal`` (4, 4) of a grasp ``width`` wide and
        ``depth`` deep: which object they close on (``on_target_at_close``, ``object_at_close``), the
        stats' slide during the approach, tilt and grasp errors of the target; returns its pose on the support."""
        st, i = self.stats, self.target
        self.watch()
        grasp = frames.tcp_to_grasp(goal, depth)
        under = self.object_closed_on(grasp, width, depth)
        st.object_at_close = f"{self.names[under]}#{under}" if under >= 0 else "none"
        st.on_target_at_close = bool(i >= 0 and under == i)
        now = self.on_support(i)
        st.slide_approach_m = self.slide(at_approach, i)
        if now is not None and self.start_on_support is not None:
            st.tilt_deg = float(np.rad2deg(np.arccos(np.clip(now[:3, 2] @ self.start_on_support[:3, 2], -1.0, 1.0))))
        if self.target_in_object is not None:
            truth = self.env.object_poses()[i] @ self.target_in_object
            e = truth[:3, :3].T @ (grasp[:3, 3] - truth[:3, 3])
            st.grasp_err_approach_m, st.grasp_err_closing_m, st.grasp_err_side_m = (float(v) for v in e)
            st.grasp_err_rot_deg = float(np.rad2deg(grasp_rotation_distance(grasp[:3, :3], truth[:3, :3])))
        return now

    def fingers_pressed_on(self, min_force: float = 1.0) -> tuple[bool, bool, bool]:
        """(whether a finger presses, more than ``min_force`` N, on an object now, on the tray now, on
        an object other than the target now)."""
        env = self.env
        fingers = (env.agent.finger1_link, env.agent.finger2_link)

        def pressed(body) -> bool:
            return any(float(np.linalg.norm(env.scene.get_pairwise_contact_forces(f, body)[0].numpy())) > min_force
                       for f in fingers)

        tray = getattr(env, "tray", None)
        on = [pressed(o) for o in env.objects]
        return any(on), tray is not None and pressed(tray), any(v for k, v in enumerate(on) if k != self.target)

    def heights(self) -> np.ndarray:
        """Every object's height (K,), m, world."""
        return self.env.object_poses()[:, 2, 3].copy()

    def lifted(self, z0: np.ndarray, lift_m: float) -> tuple[np.ndarray, bool]:
        """(which objects (K,) bool are ``lift_m`` above their heights ``z0``, whether the target is)."""
        lifted = self.heights() - z0 >= lift_m
        return lifted, bool(self.target >= 0 and lifted[self.target])

    def outcome(self, z0: np.ndarray, held: bool, lifted: np.ndarray) -> None:
        """The episode's outcome into the stats: ``success`` (the target ``held`` up long enough),
        ``wrong_object`` (another object lifted) or ``grasp_failed``; with the target's rise from ``z0``."""
        st = self.stats
        rise = self.env.object_poses()[:, 2, 3] - z0
        st.lift_m = float(rise[self.target]) if self.target >= 0 else float(rise.max(initial=0.0))
        if self.target >= 0 and held:
            st.success, st.reason = True, "success"
        elif lifted.any():
            st.reason = "wrong_object"
        else:
            st.reason = "grasp_failed"
