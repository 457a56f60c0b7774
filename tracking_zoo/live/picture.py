"""A PNG of a cloud with grippers drawn over it, as the camera sees it (matplotlib, no display)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..eval.recording import gripper_strips
from ..frames import Frame
from ..geometry import project_points
from ..grasps import GraspGroup
from .recording import score_colors

#: Points drawn at most (a random subset beyond this).
MAX_POINTS = 30000


def draw_grasps(path: str | Path, frame: Frame, grasps: GraspGroup, title: str = "", seed: int = 0,
                whole_image: bool = False) -> Path:
    """Write a PNG of ``frame``'s cloud seen through its camera (``frame.intrinsics``) with ``grasps``
    drawn over it (best on top, coloured by score: yellow best); atomic. ``whole_image``: the
    picture is the camera's image (``frame.image_size``; for a cloud's own intrinsics), else the
    cloud's extent (for a stand-in camera). Points behind the camera are left out; a cloud of
    one colour is shaded by depth (near = dark)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    uv = project_points(frame.intrinsics, frame.points)
    front = np.isfinite(uv).all(axis=1)
    pts, cols, uv = frame.points[front], frame.colors[front], uv[front]
    if len(pts) > MAX_POINTS:
        idx = np.random.default_rng(seed).choice(len(pts), MAX_POINTS, replace=False)
        pts, cols, uv = pts[idx], cols[idx], uv[idx]
    fig, ax = plt.subplots(figsize=(8, 8 * frame.image_size[1] / frame.image_size[0]), dpi=120)
    order = np.argsort(-pts[:, 2])  # far points first, near ones over them
    if len(cols) and np.ptp(cols, axis=0).max() < 1e-6:  # one colour (none in the file): shade by depth
        z = pts[:, 2]
        cols = plt.get_cmap("Greys")(0.85 - 0.6 * (z - z.min()) / max(np.ptp(z), 1e-9))[:, :3]
    ax.scatter(uv[order, 0], uv[order, 1], c=cols[order], s=1.5, linewidths=0)
    colors = score_colors(grasps.scores) / 255.0
    strips = gripper_strips(grasps)
    for i in reversed(range(len(grasps))):  # best grasp drawn last, on top
        for s in strips[2 * i : 2 * i + 2]:
            q = project_points(frame.intrinsics, s)
            q = q[np.isfinite(q).all(axis=1)]
            if len(q) > 1:
                ax.plot(q[:, 0], q[:, 1], color=colors[i], linewidth=1.6 if i else 2.4)
    if whole_image:
        ax.set_xlim(0, frame.image_size[0])
        ax.set_ylim(frame.image_size[1], 0)  # image y grows downwards
    elif len(uv):
        lo, hi = uv.min(axis=0), uv.max(axis=0)
        pad = 0.03 * (hi - lo).max()
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(hi[1] + pad, lo[1] - pad)  # image y grows downwards
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(title or f"{len(grasps)} grasps (yellow: best score)", fontsize=10)
    fig.tight_layout()
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
    return Path(path)
