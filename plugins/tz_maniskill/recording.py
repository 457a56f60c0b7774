"""Per-episode rerun recordings: camera image, cloud, tracked grasp, TCP pose, alignment errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tracking_zoo.conventions import FINGER_LENGTH


def gripper_lines(pose: np.ndarray, width: float, depth: float) -> list[np.ndarray]:
    """Line strips (list of (P, 3)) drawing a graspnet grasp (pose (4, 4)) as a U-shaped gripper."""
    R, t = pose[:3, :3], pose[:3, 3]
    a, c = R[:, 0], R[:, 1]
    tip = t + depth * a
    base = t + (depth - FINGER_LENGTH) * a
    half = 0.5 * width * c
    u = np.stack([tip + half, base + half, base - half, tip - half])
    handle = np.stack([base, base - 0.04 * a])
    return [u, handle]


class EpisodeRecorder:
    """Writes one ``.rrd`` per episode; every method is a no-op when ``path`` is None."""

    def __init__(self, path: Path | None, episode: str, image_every: int = 5, max_points: int = 1500) -> None:
        self.rec = None
        self.image_every = max(1, int(image_every))
        self.max_points = max_points
        if path is None:
            return
        import rerun as rr

        path.parent.mkdir(parents=True, exist_ok=True)
        self.rr = rr
        self.rec = rr.RecordingStream("tracking_zoo_executor", recording_id=episode)
        self.rec.save(str(path))

    def tick(self, k: int, sim_time: float, image: np.ndarray | None, world_points: np.ndarray | None,
             colors: np.ndarray | None, grasp_world: tuple[np.ndarray, float, float] | None,
             tcp_pose: np.ndarray, errors: tuple[float, float, float] | None, phase: str) -> None:
        """Log one perception tick (world frame); grasp_world = (pose (4, 4), width, depth)."""
        if self.rec is None:
            return
        rr, rec = self.rr, self.rec
        rec.set_time("tick", sequence=k)
        rec.log("sim_time_s", rr.Scalars(sim_time))
        if image is not None and k % self.image_every == 0:
            rec.log("camera/rgb", rr.Image(image[::2, ::2]).compress(jpeg_quality=75))
        if world_points is not None:
            step = max(1, len(world_points) // self.max_points)
            rec.log("world/cloud", rr.Points3D(world_points[::step], colors=colors[::step], radii=0.002))
        if grasp_world is not None:
            rec.log("world/tracked_grasp", rr.LineStrips3D(gripper_lines(*grasp_world), colors=[255, 40, 40], radii=0.002))
        else:
            rec.log("world/tracked_grasp", rr.Clear(recursive=False))
        rec.log("world/tcp", rr.Arrows3D(origins=np.repeat(tcp_pose[None, :3, 3], 3, 0), vectors=0.05 * tcp_pose[:3, :3].T,
                                         colors=[[255, 0, 0], [0, 255, 0], [0, 0, 255]]))
        if errors is not None:
            rec.log("errors/xy_cm", rr.Scalars(100 * errors[0]))
            rec.log("errors/dist_cm", rr.Scalars(100 * errors[1]))
            rec.log("errors/rot_deg", rr.Scalars(np.rad2deg(errors[2])))
        rec.log("phase", rr.TextLog(phase))

    def close(self) -> None:
        """Flush the file."""
        if self.rec is not None:
            self.rec.flush()
            self.rec = None
