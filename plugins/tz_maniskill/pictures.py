"""Per-episode picture strips: wrist-camera images at detection, pre-grasp, close and lift.

Each panel shows the wrist camera's image at that moment with a grasp drawn into it (projected
through the camera's intrinsics and pose): the target at detection, the tracked grasp at the last
perception before executing, the commanded grasp at close and at lift. Panels an episode never
reached (it failed before) are grey and say so. Written with matplotlib (Agg) as a small PNG.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracking_zoo.atomic import atomic_write_bytes
from tracking_zoo.geometry import invert_pose, project_points, transform_points

from .recording import gripper_lines

#: The strip's panels, in order.
PANELS = ("detection", "pre-grasp", "close", "lift")


@dataclass(frozen=True, eq=False)
class Panel:
    """One picture: image (H, W, 3) uint8, intrinsics (3, 3), camera_pose (4, 4) world-from-camera
    (OpenCV); grasp = (world pose (4, 4), width m, depth m) or None; note: a caption line."""

    image: np.ndarray
    intrinsics: np.ndarray
    camera_pose: np.ndarray
    grasp: tuple[np.ndarray, float, float] | None
    note: str = ""


def project(points_world: np.ndarray, intrinsics: np.ndarray, camera_pose: np.ndarray) -> np.ndarray:
    """(P, 3) world points -> (P, 2) pixel coordinates (u, v); NaN for points behind the camera."""
    return project_points(np.asarray(intrinsics, dtype=np.float64), transform_points(invert_pose(camera_pose), points_world))


class EpisodeStrip:
    """Collects the panels of one episode and writes them side by side (:meth:`save`)."""

    def __init__(self) -> None:
        self.panels: dict[str, Panel] = {}

    def add(self, name: str, panel: Panel) -> None:
        """Set panel ``name`` (one of :data:`PANELS`); a later call replaces an earlier one."""
        if name not in PANELS:
            raise ValueError(f"unknown panel '{name}', expected one of {PANELS}")
        self.panels[name] = panel

    def save(self, path: Path, title: str) -> Path:
        """Write the strip to ``path`` (PNG, temp + rename); returns ``path``."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, len(PANELS), figsize=(2.2 * len(PANELS), 2.0), dpi=100)
        for ax, name in zip(axes, PANELS):
            ax.set_axis_off()
            p = self.panels.get(name)
            if p is None:
                ax.imshow(np.full((3, 4, 3), 200, np.uint8))
                ax.text(0.5, 0.5, "not reached", ha="center", va="center", transform=ax.transAxes, fontsize=8)
                ax.set_title(name, fontsize=8)
                continue
            h, w = p.image.shape[:2]
            ax.imshow(p.image)
            if p.grasp is not None:
                for line in gripper_lines(*p.grasp):
                    uv = project(line, p.intrinsics, p.camera_pose)
                    ax.plot(uv[:, 0], uv[:, 1], color=(1.0, 0.15, 0.15), linewidth=1.5)
            ax.set_xlim(0, w)
            ax.set_ylim(h, 0)
            ax.set_title(f"{name} {p.note}".strip(), fontsize=8)
        fig.suptitle(title, fontsize=8)
        fig.tight_layout(pad=0.2, rect=(0, 0, 1, 0.9))
        buf = io.BytesIO()
        fig.savefig(buf, format="png")
        plt.close(fig)
        atomic_write_bytes(path, buf.getvalue())
        return path
