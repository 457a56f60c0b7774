"""A user's point cloud files: reading (with clear errors), writing, and making a :class:`Frame`.

Formats (points in metres, in the camera's OpenCV frame: x right, y down, z forward):

``.ply`` / ``.pcd``
    read with open3d; colours when the file has them.
``.npy``
    one array (N, 3) of xyz or (N, 6) of xyz + rgb; or an organised cloud (H, W, 3) / (H, W, 6),
    pixel (u, v) holding the point seen there (an organised ``.pcd``, HEIGHT > 1, is read as one too).
``.npz``
    ``xyz`` (or ``points``) (N, 3), optional ``rgb`` (or ``colors``) (N, 3), optional
    ``camera_pose`` (4, 4) world-from-camera (world z up, the table top at z = 0),
    ``intrinsics`` (3, 3), ``image_size`` (2,) (width, height) and ``timestamp`` (s).
    A file holding a single array is read like a ``.npy``.

Colours are floats in [0, 1] or integers in [0, 255]. An organised cloud's pixels without depth
(NaN / inf, z <= 0) are holes, dropped; its intrinsics are fitted to its grid
(:func:`estimate_intrinsics`) unless the file holds them, and its image size is its grid's. What a
file does not hold is filled in by :func:`to_frame`: grey colours (:data:`tracking_zoo.frames.NO_COLOUR`),
a camera pose from a table-plane fit (:func:`tracking_zoo.live.camera.table_camera_pose`) and
placeholder intrinsics. open3d's own messages never reach the terminal (:func:`native_output`);
a file it cannot read is a DataError quoting them.
"""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..atomic import atomic_path
from ..errors import DataError, InputError
from ..frames import Frame
from ..geometry import check_pose

EXTENSIONS = (".ply", ".pcd", ".npz", ".npy")
#: A cloud wider than this (m) along any axis is taken for one in millimetres.
MAX_EXTENT = 10.0
#: Placeholder camera of a cloud without intrinsics (no built-in plugin reads them).
DEFAULT_IMAGE_SIZE = (640, 360)
DEFAULT_FOV_DEG = 70.0


@dataclass(frozen=True, eq=False)
class Cloud:
    """One cloud file's contents.

    points (N, 3) float32 m; colors (N, 3) float32 in [0, 1] or None; camera_pose (4, 4)
    world-from-camera, intrinsics (3, 3), image_size (width, height) and timestamp (s), each
    None when the file does not hold it; path: where it was read from; intrinsics_source: where
    the intrinsics come from (``file``, ``estimated`` from an organised cloud, ``option``, or
    ``none``).
    """

    points: np.ndarray
    colors: np.ndarray | None = None
    camera_pose: np.ndarray | None = None
    intrinsics: np.ndarray | None = None
    image_size: tuple[int, int] | None = None
    timestamp: float | None = None
    path: Path | None = None
    intrinsics_source: str = "none"


def _colors(rgb: np.ndarray, n: int, where: str) -> np.ndarray:
    rgb = np.asarray(rgb)
    if rgb.shape != (n, 3):
        raise DataError(f"{where}: colours must have shape ({n}, 3) like the points, got {rgb.shape}")
    if not np.issubdtype(rgb.dtype, np.number):
        raise DataError(f"{where}: colours must be numbers, got dtype {rgb.dtype}")
    if np.issubdtype(rgb.dtype, np.integer):
        if rgb.min(initial=0) < 0 or rgb.max(initial=0) > 255:
            raise DataError(f"{where}: integer colours must lie in [0, 255]")
        return (rgb / 255.0).astype(np.float32)
    if not np.all(np.isfinite(rgb)) or rgb.min(initial=0) < 0 or rgb.max(initial=0) > 1:
        raise DataError(f"{where}: float colours must be finite and lie in [0, 1] (integers for 0-255)")
    return rgb.astype(np.float32)


def _check_points(pts: np.ndarray, where: str) -> np.ndarray:
    """The points as float64 (N, 3), or a DataError naming what is wrong."""
    if not np.issubdtype(pts.dtype, np.number):
        raise DataError(f"{where}: points must be numbers, got dtype {pts.dtype}")
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise DataError(f"{where}: points must have shape (N, 3), got {pts.shape}")
    if len(pts) == 0:
        raise DataError(f"{where}: the point cloud is empty")
    return pts.astype(np.float64)


def _finite_rows(pts: np.ndarray, where: str, drop_nonfinite: bool) -> np.ndarray:
    ok = np.all(np.isfinite(pts), axis=1)
    if ok.all():
        return ok
    bad = int((~ok).sum())
    if not drop_nonfinite:
        raise DataError(f"{where}: {bad} of {len(pts)} points are NaN or inf (depth holes?); "
                        f"remove them, or pass drop_nonfinite=true to drop them")
    if not ok.any():
        raise DataError(f"{where}: every point is NaN or inf")
    return ok


def _check_extent(pts: np.ndarray, where: str, max_extent: float) -> None:
    extent = float(np.max(pts.max(axis=0) - pts.min(axis=0)))
    if extent > max_extent:
        raise DataError(f"{where}: the cloud spans {extent:.4g} m, more than {max_extent:g} m; points must be in "
                        f"metres (is it in millimetres? divide by 1000), or raise max_extent")


@contextmanager
def native_output() -> Iterator[list[str]]:
    """Capture what C/C++ code writes to file descriptors 1 and 2 (open3d's and its readers'
    warnings) instead of letting it reach the terminal; the list gets the captured lines."""
    lines: list[str] = []
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        try:
            os.dup2(tmp.fileno(), 1)
            os.dup2(tmp.fileno(), 2)
            yield lines
        finally:
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            tmp.seek(0)
            lines.extend(line.strip() for line in tmp.read().decode("utf-8", "replace").splitlines() if line.strip())


def _pcd_size(path: Path) -> tuple[int, int] | None:
    """(WIDTH, HEIGHT) of an organised ``.pcd`` (HEIGHT > 1), else None."""
    head: dict[str, str] = {}
    with open(path, "rb") as fh:
        for raw in fh:
            key, _, value = raw.decode("ascii", "replace").strip().partition(" ")
            head[key.upper()] = value.strip()
            if key.upper() == "DATA" or len(head) > 20:
                break
    try:
        w, h = int(head.get("WIDTH", "0")), int(head.get("HEIGHT", "0"))
    except ValueError:
        return None
    return (w, h) if h > 1 and w > 1 else None


def _read_open3d(path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    """Points (N, 3) and colours of a .ply / .pcd; an organised .pcd as (H, W, 3) and (H, W, 3)."""
    import open3d as o3d

    with native_output() as said, o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        pcd = o3d.io.read_point_cloud(str(path), remove_nan_points=False, remove_infinite_points=False)
    pts = np.asarray(pcd.points)
    if len(pts) == 0:
        why = f": {'; '.join(said)}" if said else ""
        raise DataError(f"{path}: no points (an empty or unreadable {path.suffix} file{why})")
    rgb = np.asarray(pcd.colors) if pcd.has_colors() else None
    size = _pcd_size(path) if path.suffix.lower() == ".pcd" else None
    if size is not None and size[0] * size[1] == len(pts):
        w, h = size
        return pts.reshape(h, w, 3), None if rgb is None else rgb.reshape(h, w, 3)
    return pts, rgb


def _split_columns(arr: np.ndarray, where: str) -> tuple[np.ndarray, np.ndarray | None]:
    if arr.ndim in (2, 3) and arr.shape[-1] == 6:
        return arr[..., :3], arr[..., 3:]
    if arr.ndim in (2, 3) and arr.shape[-1] == 3:
        return arr, None
    raise DataError(f"{where}: expected an array of shape (N, 3) (xyz) or (N, 6) (xyz + rgb), or an organised "
                    f"(H, W, 3) / (H, W, 6), got {arr.shape}")


def estimate_intrinsics(grid: np.ndarray) -> np.ndarray | None:
    """Pinhole intrinsics (3, 3) of an organised cloud (H, W, 3) (pixel (u, v) holds the point seen
    there: u = fx x / z + cx, v = fy y / z + cy), fitted by least squares over the pixels with depth;
    None when fewer than 10 have depth or the fit misses by more than half a pixel."""
    h, w = grid.shape[:2]
    v, u = np.mgrid[0:h, 0:w]
    pts = grid.reshape(-1, 3).astype(np.float64)
    ok = np.all(np.isfinite(pts), axis=1) & (pts[:, 2] > 0)
    if ok.sum() < 10:
        return None
    p, uv = pts[ok], np.stack([u.reshape(-1)[ok], v.reshape(-1)[ok]], axis=1).astype(np.float64)
    K = np.eye(3)
    for axis in (0, 1):
        A = np.stack([p[:, axis] / p[:, 2], np.ones(len(p))], axis=1)
        (f, c), *_ = np.linalg.lstsq(A, uv[:, axis], rcond=None)
        if not f > 0 or np.sqrt(np.mean((A @ (f, c) - uv[:, axis]) ** 2)) > 0.5:
            return None
        K[axis, axis], K[axis, 2] = f, c
    return K


def _flatten_organised(pts: np.ndarray, rgb: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
    """An organised cloud's points (N, 3) and colours without its holes (pixels with no depth:
    NaN / inf or z <= 0)."""
    flat = pts.reshape(-1, 3)
    with np.errstate(invalid="ignore"):
        ok = np.all(np.isfinite(flat), axis=1) & (flat[:, 2] > 0)
    return flat[ok], None if rgb is None else np.asarray(rgb).reshape(-1, 3)[ok]


def _first_key(z, names: tuple[str, ...]) -> str | None:
    return next((k for k in names if k in z.files), None)


def _read_npz(path: Path) -> dict:
    try:
        z = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as exc:
        raise DataError(f"cannot read {path}: {exc}") from None
    with z:
        key = _first_key(z, ("xyz", "points"))
        if key is None:
            if len(z.files) != 1:
                raise DataError(f"{path}: no 'xyz' (or 'points') array; the file holds {', '.join(z.files) or 'nothing'}")
            pts, rgb = _split_columns(z[z.files[0]], str(path))
            return {"points": pts, "colors": rgb}
        out: dict = {"points": z[key]}
        rkey = _first_key(z, ("rgb", "colors"))
        out["colors"] = z[rkey] if rkey else None
        for name in ("camera_pose", "intrinsics", "image_size", "timestamp"):
            out[name] = z[name] if name in z.files else None
        return out


def read_cloud(path: str | Path, max_extent: float = MAX_EXTENT, drop_nonfinite: bool = False) -> Cloud:
    """Read a cloud file (formats: module docstring); returns a :class:`Cloud`.

    Raises DataError for a missing file, an unknown extension and every problem
    :func:`make_cloud` refuses.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"no such cloud file: {path}")
    ext = path.suffix.lower()
    if ext not in EXTENSIONS:
        raise DataError(f"{path}: unknown cloud format '{path.suffix}'; use one of {', '.join(EXTENSIONS)}")
    if ext in (".ply", ".pcd"):
        pts, rgb = _read_open3d(path)
        fields: dict = {"points": pts, "colors": rgb}
    elif ext == ".npy":
        try:
            arr = np.load(path, allow_pickle=False)
        except (OSError, ValueError, EOFError) as exc:
            raise DataError(f"cannot read {path}: {exc}") from None
        pts, rgb = _split_columns(arr, str(path))
        fields = {"points": pts, "colors": rgb}
    else:
        fields = _read_npz(path)
    return make_cloud(where=str(path), max_extent=max_extent, drop_nonfinite=drop_nonfinite, path=path, **fields)


def make_cloud(points: np.ndarray, colors: np.ndarray | None = None, *, camera_pose: np.ndarray | None = None,
               intrinsics: np.ndarray | None = None, image_size=None, timestamp: float | None = None,
               where: str = "cloud", max_extent: float = MAX_EXTENT, drop_nonfinite: bool = False,
               path: Path | None = None) -> Cloud:
    """A checked :class:`Cloud` from arrays: points (N, 3) m, colors (N, 3) (floats in [0, 1] or
    integers in [0, 255]) and the optional camera fields.

    Raises DataError naming ``where`` for: a wrong shape or dtype, an empty cloud, NaN / inf points
    (unless ``drop_nonfinite``, which drops those rows), a cloud wider than ``max_extent`` m
    (likely millimetres), bad colours or camera fields.
    """
    points = np.asarray(points)
    source = "none" if intrinsics is None else "file"
    if points.ndim == 3 and points.shape[-1] == 3 and np.issubdtype(points.dtype, np.number):
        if colors is not None and np.shape(colors) != points.shape:
            raise DataError(f"{where}: colours must have shape {points.shape} like the organised points, got {np.shape(colors)}")
        if intrinsics is None and (K := estimate_intrinsics(points)) is not None:
            intrinsics, source = K, "estimated"
        image_size = image_size if image_size is not None else (points.shape[1], points.shape[0])
        grid = points.shape
        points, colors = _flatten_organised(points, colors)
        if len(points) == 0:
            raise DataError(f"{where}: no pixel of the organised {grid} cloud has depth (all NaN, inf or z <= 0)")
    pts = _check_points(points, where)
    rgb = None if colors is None else _colors(colors, len(pts), where)
    keep = _finite_rows(pts, where, drop_nonfinite)
    pts = pts[keep]
    rgb = None if rgb is None else rgb[keep]
    _check_extent(pts, where, max_extent)
    fields = {"camera_pose": camera_pose, "intrinsics": intrinsics, "image_size": image_size, "timestamp": timestamp}
    return Cloud(pts.astype(np.float32), rgb, *_camera_fields(fields, where), path=path, intrinsics_source=source)


def _camera_fields(fields: dict, where: str) -> tuple:
    pose = fields.get("camera_pose")
    if pose is not None:
        try:
            pose = check_pose(np.asarray(pose, dtype=np.float64), f"{where}: camera_pose")
        except InputError as exc:
            raise DataError(str(exc)) from None
    K = fields.get("intrinsics")
    if K is not None:
        K = np.asarray(K, dtype=np.float64)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)):
            raise DataError(f"{where}: intrinsics must be a finite (3, 3) matrix, got shape {K.shape}")
    size = fields.get("image_size")
    if size is not None:
        size = np.asarray(size).reshape(-1)
        if size.shape != (2,) or not np.all(size > 0):
            raise DataError(f"{where}: image_size must be two positive numbers (width, height)")
        size = (int(size[0]), int(size[1]))
    stamp = fields.get("timestamp")
    if stamp is not None:
        stamp = float(np.asarray(stamp).reshape(()))
        if not np.isfinite(stamp):
            raise DataError(f"{where}: timestamp must be finite")
    return pose, K, size, stamp


def default_intrinsics(image_size: tuple[int, int] = DEFAULT_IMAGE_SIZE) -> np.ndarray:
    """Placeholder (3, 3) pinhole intrinsics of an ``image_size`` camera with a 70 deg horizontal view."""
    from ..objects.render import intrinsics

    return intrinsics(int(image_size[0]), int(image_size[1]), DEFAULT_FOV_DEG)


def parse_intrinsics(spec: str) -> tuple[np.ndarray, tuple[int, int] | None]:
    """(K (3, 3), image size or None) from ``fx,fy,cx,cy[,width,height]`` or a file holding K
    (``.npy`` (3, 3), or text readable by ``np.loadtxt``); a DataError naming what is wrong."""
    where = f"--intrinsics {spec}"
    if Path(spec).is_file():
        try:
            K = np.load(spec, allow_pickle=False) if spec.lower().endswith(".npy") else np.loadtxt(spec)
        except (OSError, ValueError, EOFError) as exc:
            raise DataError(f"{where}: cannot read it: {exc}") from None
        K, size = np.asarray(K, np.float64), None
    else:
        try:
            values = [float(v) for v in spec.split(",")]
        except ValueError:
            raise DataError(f"{where}: expected fx,fy,cx,cy[,width,height] in pixels or a file holding a (3, 3) matrix") from None
        if len(values) not in (4, 6):
            raise DataError(f"{where}: expected 4 or 6 numbers (fx,fy,cx,cy[,width,height]), got {len(values)}")
        fx, fy, cx, cy = values[:4]
        K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
        size = (int(values[4]), int(values[5])) if len(values) == 6 else None
    if K.shape != (3, 3) or not np.all(np.isfinite(K)) or not (K[0, 0] > 0 and K[1, 1] > 0):
        raise DataError(f"{where}: intrinsics must be a finite (3, 3) matrix with fx, fy > 0")
    if size is not None and min(size) <= 0:
        raise DataError(f"{where}: width and height must be positive")
    return K, size


def image_size_of(K: np.ndarray) -> tuple[int, int]:
    """(width, height) of a camera whose principal point (K's cx, cy) is the image centre."""
    return max(1, int(round(2 * K[0, 2]))), max(1, int(round(2 * K[1, 2])))


def to_frame(cloud: Cloud, index: int = 0, timestamp: float | None = None, camera_pose: np.ndarray | None = None) -> Frame:
    """The :class:`Frame` of a cloud (``index``: its frame number).

    ``timestamp`` (s), when given, replaces the file's (a sequence's ``timestamps.txt``); without
    either it is ``index``. The file's camera pose comes first, then ``camera_pose``, then a
    table-plane fit. Missing colours are grey; missing intrinsics a placeholder camera; a missing
    image size that of the intrinsics' principal point (the image centre).
    """
    from .camera import table_camera_pose

    pose = cloud.camera_pose if cloud.camera_pose is not None else camera_pose
    if pose is None:
        pose = table_camera_pose(cloud.points)
    K = cloud.intrinsics
    size = cloud.image_size or (DEFAULT_IMAGE_SIZE if K is None else image_size_of(K))
    K = K if K is not None else default_intrinsics(size)
    stamp = timestamp if timestamp is not None else (cloud.timestamp if cloud.timestamp is not None else float(index))
    return Frame(cloud.points, cloud.colors, float(stamp), K, pose, size, index)


def save_frame(path: str | Path, frame: Frame) -> Path:
    """Write a frame as a ``.npz`` cloud file holding everything a detector and tracker see
    (xyz, rgb, camera_pose, intrinsics, image_size, timestamp), bit for bit; atomic."""
    path = Path(path)
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez(tmp, xyz=frame.points, rgb=frame.colors, camera_pose=frame.camera_pose, intrinsics=frame.intrinsics,
                 image_size=np.asarray(frame.image_size, np.int64), timestamp=np.float64(frame.timestamp))
    return path
