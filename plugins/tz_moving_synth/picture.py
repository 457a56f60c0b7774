"""A PNG of one stored frame: the cloud splatted into the image, the targets drawn as grippers."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tracking_zoo.conventions import FINGER_LENGTH
from tracking_zoo.grasps import GraspGroup

PALETTE = [(255, 255, 255), (255, 60, 60), (60, 200, 255), (255, 220, 0), (120, 255, 120),
           (255, 120, 255), (255, 150, 40), (150, 150, 255), (0, 255, 200), (200, 255, 0)]


def gripper_lines(grasps: GraspGroup) -> np.ndarray:
    """(M, 4, 2, 3) line segments of each gripper (two fingers, palm, approach stem) in the grasps' frame."""
    out = []
    for R, t, w, d in zip(grasps.rotation_matrices, grasps.translations, grasps.widths, grasps.depths):
        base = d - FINGER_LENGTH
        local = np.array([
            [[base, -w / 2, 0], [d, -w / 2, 0]],
            [[base, w / 2, 0], [d, w / 2, 0]],
            [[base, -w / 2, 0], [base, w / 2, 0]],
            [[base - 0.04, 0, 0], [base, 0, 0]],
        ])
        out.append(local @ R.T + t)
    return np.asarray(out).reshape(-1, 4, 2, 3)


def frame_picture(points: np.ndarray, colors: np.ndarray, K: np.ndarray, size: tuple[int, int],
                  grasps: GraspGroup, present: np.ndarray | None, path: str | Path, splat: int = 2,
                  background: np.ndarray | None = None) -> Path:
    """Write a PNG: points (N, 3) camera frame with colours (N, 3) in [0, 1] (z-buffered splats of
    ``splat`` px) or, when given, the image ``background`` (H, W, 3) uint8; each grasp drawn as a
    gripper in its track colour (grey when not present)."""
    from PIL import Image

    W, H = size
    if background is not None:
        return _draw(Image.fromarray(background), K, grasps, present, path)
    img = np.full((H, W, 3), 30, np.uint8)
    zbuf = np.full((H, W), np.inf)
    p = np.asarray(points, np.float64)
    u = (K[0, 0] * p[:, 0] / p[:, 2] + K[0, 2]).astype(int)
    v = (K[1, 1] * p[:, 1] / p[:, 2] + K[1, 2]).astype(int)
    c = (np.clip(colors, 0, 1) * 255).astype(np.uint8)
    order = np.argsort(-p[:, 2])  # far first, near overwrite
    for du in range(splat):
        for dv in range(splat):
            uu, vv = u[order] + du, v[order] + dv
            ok = (uu >= 0) & (uu < W) & (vv >= 0) & (vv < H)
            img[vv[ok], uu[ok]] = c[order][ok]
            zbuf[vv[ok], uu[ok]] = np.minimum(zbuf[vv[ok], uu[ok]], p[order][ok, 2])
    return _draw(Image.fromarray(img), K, grasps, present, path)


def _draw(im, K: np.ndarray, grasps: GraspGroup, present: np.ndarray | None, path: str | Path) -> Path:
    from PIL import ImageDraw

    draw = ImageDraw.Draw(im)
    for m, segs in enumerate(gripper_lines(grasps)):
        tid = int(grasps.track_ids[m]) if grasps.track_ids[m] >= 0 else m
        color = PALETTE[tid % len(PALETTE)] if present is None or present[m] else (140, 140, 140)
        for a, b in segs:
            if a[2] <= 0 or b[2] <= 0:
                continue
            pa = (K[0, 0] * a[0] / a[2] + K[0, 2], K[1, 1] * a[1] / a[2] + K[1, 2])
            pb = (K[0, 0] * b[0] / b[2] + K[0, 2], K[1, 1] * b[1] / b[2] + K[1, 2])
            draw.line([pa, pb], fill=color, width=2)
        tip = segs[3][0]
        if tip[2] > 0:
            draw.text((K[0, 0] * tip[0] / tip[2] + K[0, 2] + 2, K[1, 1] * tip[1] / tip[2] + K[1, 2] - 10), str(tid), fill=color)
    path = Path(path)
    im.save(path)
    return path


def sequence_picture(seq, j: int, path: str | Path, rendered: bool = True) -> Path:
    """PNG of frame j of a stored moving_synth sequence with its targets (ground truth of frame j).

    rendered: re-render the noise-free colour image from the stored poses and the split's object set
    (else splat the stored cloud).
    """
    import json

    frames = list(seq.frames())
    truth = seq.truth().frames[j]
    f = frames[j]
    background = None
    if rendered:
        from .objects_io import models_by_name
        from .render import Renderer
        from .storage import MANIFEST

        manifest = json.loads((seq.folder / MANIFEST).read_text())
        models = models_by_name(manifest["object_set"])
        d = seq._load()
        r = Renderer([models[n] for n in seq.object_names], list(d["object_ids"]), f.intrinsics, *f.image_size)
        world = np.einsum("ij,kjl->kil", f.camera_pose, d["object_poses"][j])
        background = r.image(r.render(world, f.camera_pose), f.camera_pose)
    return frame_picture(f.points, f.colors, f.intrinsics, f.image_size, truth.targets, truth.presence, path,
                         background=background)
