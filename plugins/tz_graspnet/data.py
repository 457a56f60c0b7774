"""The cached training set: dense object labels + moving_synth's training-stream scenes -> per-frame samples.

Layout under the data folder (``TrainConfig.data``, relative to ``$TRACKING_ZOO_DATA``)::

    manifest.json                 format version, object set, scene counts, generator config
    labels/<object>.npz           per-object dense labels in compact form (see ObjectTable)
    scenes/<split>_<i>.npz        points (F, N, 3) int16 (0.1 mm), point_object_ids (F, N),
                                  object_ids (K,), object_names (K,), object_poses (F, K, 4, 4),
                                  camera_poses (F, 4, 4)

Labels per sample follow graspnet-baseline's dataset: friction coefficients where
the grasp is feasible and collision-free (self-collision from the annotation,
table collision computed here for the sample's pose), 0 elsewhere; grasp points
more than 1 cm from the object's observed points are dropped.

The tolerance label: graspnet-baseline reads precomputed tolerance files we do
not have; here the tolerance of a feasible grasp is the largest radius r in
{1, ..., 5} cm such that, for every radius up to r, at least half of the
object's grasp points within that radius also have a feasible grasp at the same
view, angle and depth (how far the grasp centre can move and still succeed);
0 when even r = 1 cm fails. ("Every point" instead of "half" leaves almost all
labels at 0 with this lattice's ~7 points per 1 cm ball.)
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracking_zoo.atomic import atomic_path
from tracking_zoo.conventions import FINGER_LENGTH, FINGER_WIDTH, FRICTION_COEFFS, GRIPPER_HEIGHT
from tracking_zoo.errors import DataError
from tracking_zoo.interfaces import Dataset, TrainingSequence, TrainingStream
from tracking_zoo.paths import data_root, resolve_path
from tracking_zoo.progress import status, track

DATA_FORMAT_VERSION = 1
TRAINING_DATASET = "moving_synth"  # the dataset whose training stream the scenes come from
POINT_SCALE = 1e-4  # m per stored int16 unit
TOLERANCE_RADII = (0.01, 0.02, 0.03, 0.04, 0.05)
TOLERANCE_SHARE = 0.5
VISIBLE_DIST = 0.01  # m: grasp points farther than this from the object's observed points are dropped


def data_folder(spec: str) -> Path:
    """The training-set folder: absolute, or relative to ``$TRACKING_ZOO_DATA``."""
    return resolve_path(spec, base=data_root())


@dataclass
class ObjectTable:
    """One object's dense labels, compact: points (P, 3) float32 object frame; angles (A,);
    depths (D,); mu (P, V, A, D) float32 (0 = infeasible or self-colliding); widths and
    tolerance (P, V, A, D) float32 m; rotations (V, A, 3, 3) float32 lattice rotations."""

    points: np.ndarray
    angles: np.ndarray
    depths: np.ndarray
    mu: np.ndarray
    widths: np.ndarray
    tolerance: np.ndarray
    rotations: np.ndarray


def tolerance_labels(points: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """points (P, 3), ok (P, V, A, D) bool -> tolerance (P, V, A, D) float32 m (see the module docstring)."""
    from scipy.spatial import cKDTree

    p = len(points)
    flat = ok.reshape(p, -1)
    tol = np.zeros(flat.shape, np.float32)
    tree = cKDTree(points)
    still = flat.copy()
    for r in TOLERANCE_RADII:
        nbrs = tree.query_ball_point(points, r)
        for i, nb in enumerate(nbrs):
            still[i] &= flat[nb].mean(axis=0) >= TOLERANCE_SHARE
        tol[still] = r
    return tol.reshape(ok.shape)


def object_table(ann) -> ObjectTable:
    """An :class:`~tracking_zoo.objects.annotation.ObjectAnnotation` -> :class:`ObjectTable`."""
    ok = (ann.scores > 0) & ~ann.collision
    mu = np.where(ok, ann.scores, 0.0).astype(np.float32)
    return ObjectTable(
        points=ann.points.astype(np.float32),
        angles=np.asarray(ann.angles, np.float32),
        depths=np.asarray(ann.depths, np.float32),
        mu=mu,
        widths=ann.widths.astype(np.float32),
        tolerance=tolerance_labels(ann.points, ok),
        rotations=ann.rotations().astype(np.float32),
    )


def _save_npz(path: Path, **arrays) -> None:
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, **arrays)


def _mu_codes(mu: np.ndarray) -> np.ndarray:
    """mu values -> uint8 codes (0 = none, i + 1 = FRICTION_COEFFS[i])."""
    codes = np.zeros(mu.shape, np.uint8)
    for i, f in enumerate(FRICTION_COEFFS):
        codes[np.isclose(mu, f, atol=1e-4)] = i + 1
    return codes


def save_table(path: Path, t: ObjectTable) -> None:
    """Write an ObjectTable compactly (mu as codes, widths and tolerance in 0.1 mm uint16)."""
    _save_npz(path, points=t.points, angles=t.angles, depths=t.depths, mu=_mu_codes(t.mu),
              widths=np.round(t.widths * 1e4).astype(np.uint16), tolerance=np.round(t.tolerance * 1e4).astype(np.uint16),
              rotations=t.rotations)


def load_table(path: Path) -> ObjectTable:
    """Read :func:`save_table`'s file; DataError when unreadable."""
    try:
        with np.load(path) as z:
            lut = np.array((0.0, *FRICTION_COEFFS), np.float32)
            return ObjectTable(z["points"], z["angles"], z["depths"], lut[z["mu"]], z["widths"].astype(np.float32) * 1e-4,
                               z["tolerance"].astype(np.float32) * 1e-4, z["rotations"])
    except (OSError, KeyError, ValueError) as exc:
        raise DataError(f"graspnet training labels {path} are unreadable: {exc}") from None


def build_training_set(folder: Path, train_scenes: int, val_scenes: int, objects: str = "train",
                       frames_per_scene: int = 2, seed: int = 0) -> Path:
    """Generate (or complete) the cached training set in ``folder``; returns it. Resumable: existing files are kept.

    The scenes are the training stream of the dataset :data:`TRAINING_DATASET` (streams ``gn_train``
    and ``gn_val`` of ``objects``, ``seed``), drawn through the core's dataset interface.
    """
    folder.mkdir(parents=True, exist_ok=True)
    _write_labels(folder, objects)
    dataset = None
    for split, count in (("train", train_scenes), ("val", val_scenes)):
        stream = TrainingStream(objects=objects, frames=frames_per_scene, seed=seed, name=f"gn_{split}")
        for i in track(range(count), f"graspnet {split} scenes"):
            path = folder / "scenes" / f"{split}_{i:04d}.npz"
            if path.exists():
                continue
            dataset = dataset or _training_dataset()
            _save_scene(path, dataset.training_sequence(stream, i))
    manifest = {"format_version": DATA_FORMAT_VERSION, "objects": objects, "train_scenes": train_scenes,
                "val_scenes": val_scenes, "frames_per_scene": frames_per_scene, "seed": seed,
                "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    status(f"graspnet training set ready: {folder}")
    return folder


def _write_labels(folder: Path, objects: str) -> None:
    """The dense labels of every object of the set ``objects`` not yet in ``folder/labels``."""
    from tracking_zoo.objects import annotation
    from tracking_zoo.objects.library import load_object_set

    for obj in track(load_object_set(objects), "graspnet labels"):
        path = folder / "labels" / f"{obj.name}.npz"
        if not path.exists():
            save_table(path, object_table(annotation.annotate(obj)))


def _training_dataset() -> Dataset:
    """:data:`TRAINING_DATASET` (its default config), built through the registry."""
    from omegaconf import OmegaConf

    from tracking_zoo.config import build

    return build("dataset", OmegaConf.create({"name": TRAINING_DATASET}))


def _save_scene(path: Path, seq: TrainingSequence) -> None:
    """One scene in the layout of the module docstring (points as int16 multiples of POINT_SCALE)."""
    points = np.clip(np.round(seq.points / POINT_SCALE), -32767, 32767).astype(np.int16)
    t = seq.truth
    _save_npz(path, points=points, point_object_ids=t.point_object_ids, object_ids=t.object_ids,
              object_names=np.array(t.object_names), object_poses=t.object_poses, camera_poses=seq.camera_poses)


def table_collision(t: ObjectTable, pose_cam: np.ndarray, camera_pose: np.ndarray) -> np.ndarray:
    """(P, V, A, D) bool: the gripper's fingers or base reach below the table (world z < 0).

    Exact for the box gripper: a box [lo, hi] in the grasp frame has lowest world z
    t_z + sum_k min(lo_k u_k, hi_k u_k), with u the world z axis in grasp coordinates.
    """
    world = camera_pose @ pose_cam  # world-from-object
    Rw, tw = world[:3, :3].astype(np.float32), world[:3, 3].astype(np.float32)
    u = np.einsum("j,vajk->vak", Rw[2], t.rotations)  # (V, A, 3) world z row of each grasp rotation
    cz = t.points @ Rw[2] + tw[2]  # (P,) grasp centre heights
    w = t.widths / 2  # (P, V, A, D)
    d = t.depths[None, None, None, :]
    ux, uy, uz = (u[None, :, :, None, k] for k in range(3))
    low = lambda lo, hi, uk: np.minimum(lo * uk, hi * uk)  # noqa: E731
    zpart = -abs(uz) * GRIPPER_HEIGHT / 2
    fingers_x = low(d - FINGER_LENGTH, d, ux)
    left = fingers_x + low(-w - FINGER_WIDTH, -w, uy)
    right = fingers_x + low(w, w + FINGER_WIDTH, uy)
    base = low(d - FINGER_LENGTH - FINGER_WIDTH, d - FINGER_LENGTH, ux) + low(-w - FINGER_WIDTH, w + FINGER_WIDTH, uy)
    lowest = np.minimum(np.minimum(left, right), base) + zpart + cz[:, None, None, None]
    return lowest < 0.0


def table_collision_at(t: ObjectTable, pose_cam: np.ndarray, camera_pose: np.ndarray, cells: tuple,
                       cell_widths: np.ndarray | None = None) -> np.ndarray:
    """:func:`table_collision` at some cells only: ``cells`` = (p, v, a, d) index arrays (L,) -> (L,) bool.

    Training only needs the feasible cells (a few percent of the lattice). ``cell_widths``
    (L,) = ``t.widths[cells]`` may be passed precomputed.
    """
    p, v, a, d = cells
    world = camera_pose @ pose_cam
    Rw, tw = world[:3, :3].astype(np.float32), world[:3, 3].astype(np.float32)
    u = np.einsum("j,vajk->vak", Rw[2], t.rotations)[v, a]  # (L, 3): world z in each grasp frame
    cz = (t.points @ Rw[2] + tw[2])[p]
    w = (t.widths[p, v, a, d] if cell_widths is None else cell_widths) / 2
    dep = t.depths[d]
    ux, uy, uz = u[:, 0], u[:, 1], u[:, 2]
    # lowest point of each box = sum over axes of min(lo * u, hi * u)
    ax = np.minimum((dep - FINGER_LENGTH) * ux, dep * ux)
    ay_left = np.minimum((-w - FINGER_WIDTH) * uy, -w * uy)
    ay_right = np.minimum(w * uy, (w + FINGER_WIDTH) * uy)
    bx = np.minimum((dep - FINGER_LENGTH - FINGER_WIDTH) * ux, (dep - FINGER_LENGTH) * ux)
    by = -np.abs(uy) * (w + FINGER_WIDTH)
    lowest = np.minimum(ax + np.minimum(ay_left, ay_right), bx + by)
    return lowest - np.abs(uz) * (GRIPPER_HEIGHT / 2) + cz < 0.0


class TrainingSet:
    """Samples of the cached training set: ``sample(split, i, rng)`` -> (points (n, 3), SceneLabels)."""

    def __init__(self, folder: Path, num_points: int) -> None:
        if not (folder / "manifest.json").exists():
            raise DataError(f"graspnet training set {folder} is incomplete (no manifest.json); run tz train to build it")
        self.folder, self.num_points = folder, num_points
        self.manifest = json.loads((folder / "manifest.json").read_text())
        if self.manifest.get("format_version", 0) > DATA_FORMAT_VERSION:
            raise DataError(f"graspnet training set {folder} has format {self.manifest['format_version']}, newer than {DATA_FORMAT_VERSION}")
        self._tables: dict[str, ObjectTable] = {}
        self._cells: dict[str, tuple] = {}
        self.files = {s: sorted((folder / "scenes").glob(f"{s}_*.npz")) for s in ("train", "val")}
        if not self.files["train"]:
            raise DataError(f"graspnet training set {folder} has no training scenes")

    def table(self, name: str) -> ObjectTable:
        """The labels of one object (loaded once)."""
        if name not in self._tables:
            self._tables[name] = load_table(self.folder / "labels" / f"{name}.npz")
            cells = np.nonzero(self._tables[name].mu > 0)
            self._cells[name] = (cells, self._tables[name].widths[cells])
        return self._tables[name]

    def frames(self, split: str) -> list[tuple[Path, int]]:
        """Every (scene file, frame) of a split."""
        out = []
        for f in self.files[split]:
            with np.load(f) as z:
                out += [(f, j) for j in range(len(z["camera_poses"]))]
        return out

    def sample(self, path: Path, j: int, rng: np.random.Generator):
        """One training sample: (points (n, 3) float32, SceneLabels, info dict with poses and names)."""
        from scipy.spatial import cKDTree

        from .detector import sample_indices
        from .labels import SceneLabels, numpy_labels_to_torch

        import torch

        with np.load(path) as z:
            pts = z["points"][j].astype(np.float32) * np.float32(POINT_SCALE)
            pids = z["point_object_ids"][j].astype(np.int64)
            ids, names = z["object_ids"], [str(n) for n in z["object_names"]]
            poses, cam = z["object_poses"][j], z["camera_poses"][j]
        sel = sample_indices(len(pts), self.num_points, rng)
        cloud, cloud_ids = pts[sel], pids[sel]
        objects = []
        for oid, name, pose in zip(ids, names, poses):
            observed = pts[pids == oid]
            if len(observed) == 0:
                continue
            t = self.table(name)
            cam_pts = t.points @ pose[:3, :3].T.astype(np.float32) + pose[:3, 3].astype(np.float32)
            near, _ = cKDTree(observed).query(cam_pts, distance_upper_bound=VISIBLE_DIST)
            keep = np.isfinite(near)
            if not keep.any():
                continue
            cells, cell_widths = self._cells[name]
            mu = t.mu.copy()
            hit = table_collision_at(t, pose, cam, cells, cell_widths)
            mu[tuple(c[hit] for c in cells)] = 0.0
            mu = mu[keep]
            objects.append(numpy_labels_to_torch(t.points[keep], pose, mu, t.widths[keep], t.tolerance[keep]))
        labels = SceneLabels(torch.from_numpy((cloud_ids > 0).astype(np.int64)), objects)
        info = {"object_ids": ids, "object_names": names, "object_poses": poses, "camera_pose": cam,
                "point_object_ids": cloud_ids, "full_points": pts, "full_point_object_ids": pids}
        return cloud, labels, info


def describe(folder: Path) -> dict:
    """The manifest of a training set, for the checkpoint manifest."""
    m = json.loads((folder / "manifest.json").read_text())
    m["folder"] = str(folder)
    return m


