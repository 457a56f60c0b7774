"""On-disk format of a generated split (see docs/data-format.md) and its lazy reader.

A split folder holds ``MANIFEST.json`` (written last; its presence marks the folder complete),
``objects.npz`` (the meshes) and one ``seq_NNNN.npz`` per sequence. Every ``.npz`` is written
with fixed zip timestamps so that the same config gives the same bytes.
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from tracking_zoo.atomic import sha256_file
from tracking_zoo.errors import DataError
from tracking_zoo.frames import Frame, FrameTruth, ObjectInfo, SequenceTruth, Symmetry
from tracking_zoo.geometry import invert_pose
from tracking_zoo.grasps import GraspGroup

FORMAT_VERSION = 1
MANIFEST = "MANIFEST.json"
POINT_SCALE = 1e-4  # m per int16 unit: points are stored as int16 multiples of 0.1 mm (range +-3.27 m)

SEQUENCE_KEYS = {
    "points": np.int16,  # (T, N, 3), units of POINT_SCALE, camera frame
    "colors": np.uint8,  # (T, N, 3)
    "point_object_ids": np.uint8,  # (T, N), 0 = table / background
    "timestamps": np.float64,  # (T,)
    "camera_poses": np.float64,  # (T, 4, 4) world-from-camera
    "intrinsics": np.float64,  # (3, 3)
    "image_size": np.int64,  # (2,) width, height
    "object_ids": np.int64,  # (K,)
    "object_poses": np.float64,  # (T, K, 4, 4) camera-from-object
    "moving": np.bool_,  # (K,)
    "references": np.float64,  # (R, 17) graspnet layout, frame 0, camera frame
    "contacts": np.float64,  # (R, 2, 3) contact points in their object's frame
    "presence": np.bool_,  # (T, R)
}


def write_npz(path: Path, arrays: dict[str, np.ndarray]) -> str:
    """Write arrays as a compressed .npz with fixed timestamps; return the file's sha256."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for key in sorted(arrays):
            member = io.BytesIO()
            np.lib.format.write_array(member, np.ascontiguousarray(arrays[key]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{key}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zf.writestr(info, member.getvalue(), compresslevel=6)
    data = buf.getvalue()
    path.write_bytes(data)
    return hashlib.sha256(data).hexdigest()


def read_npz(path: Path, keys: dict[str, type], sha256: str | None = None) -> dict[str, np.ndarray]:
    """Read and check an .npz: present, matching its manifest checksum, every key with its dtype."""
    if not path.is_file():
        raise DataError(f"{path}: missing data file (regenerate with 'tz data generate')")
    if sha256 is not None and sha256_file(path) != sha256:
        raise DataError(f"{path}: checksum does not match {MANIFEST} (corrupt or modified); delete the folder and regenerate")
    try:
        with np.load(path, allow_pickle=False) as z:
            out = {k: z[k] for k in z.files}
    except Exception as exc:  # zipfile, numpy and OS errors all mean the same here
        raise DataError(f"{path}: cannot read ({type(exc).__name__}: {exc})") from None
    for key, dtype in keys.items():
        if key not in out:
            raise DataError(f"{path}: key '{key}' is missing")
        if out[key].dtype != np.dtype(dtype):
            raise DataError(f"{path}: key '{key}' has dtype {out[key].dtype}, expected {np.dtype(dtype)}")
    return out


def read_manifest(folder: Path) -> dict:
    """Read and check ``MANIFEST.json`` of a split folder (complete, this format version or older)."""
    path = folder / MANIFEST
    if not folder.is_dir():
        raise DataError(f"{folder}: data folder does not exist (generate it with 'tz data generate')")
    if not path.is_file():
        raise DataError(f"{path}: missing; the folder {folder} is incomplete (interrupted generation?); delete it and regenerate")
    try:
        manifest = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(manifest, dict) or not isinstance(manifest.get("format_version"), int):
        raise DataError(f"{path}: no integer 'format_version'")
    version = manifest["format_version"]
    if version > FORMAT_VERSION:
        raise DataError(
            f"{path}: format version {version} is newer than this tracking-zoo reads ({FORMAT_VERSION}); upgrade tracking-zoo"
        )
    for key in ("dataset", "split", "sequences", "objects"):
        if key not in manifest:
            raise DataError(f"{path}: key '{key}' is missing")
    return manifest


class MovingSynthSequence:
    """One stored sequence (the :class:`tracking_zoo.Sequence` protocol), loaded on first use."""

    def __init__(self, folder: Path, split: str, entry: dict, objects: dict[str, dict]) -> None:
        self.folder = folder
        self.split = split
        self.name = str(entry["name"])
        self._entry = entry
        self._objects_meta = objects
        self._data: dict[str, np.ndarray] | None = None

    # -- loading -------------------------------------------------------------
    def _load(self) -> dict[str, np.ndarray]:
        if self._data is None:
            self._data = read_npz(self.folder / self._entry["file"], SEQUENCE_KEYS, self._entry.get("sha256"))
        return self._data

    @property
    def num_frames(self) -> int:
        """Number of frames T."""
        return int(self._entry["num_frames"])

    @property
    def object_names(self) -> list[str]:
        """Model name of each object id 1..K, in id order."""
        return list(self._entry["object_names"])

    @property
    def references(self) -> GraspGroup:
        """The R reference grasps in frame 0's camera frame, track ids 0..R-1, object ids set."""
        refs = self._load()["references"]
        return GraspGroup(refs, np.arange(len(refs), dtype=np.int64))

    def frames(self) -> Iterator[Frame]:
        """The observations, in order (no ground truth)."""
        d = self._load()
        w, h = (int(x) for x in d["image_size"])
        for j in range(self.num_frames):
            yield Frame(
                points=d["points"][j].astype(np.float32) * np.float32(POINT_SCALE),
                colors=d["colors"][j].astype(np.float32) / np.float32(255.0),
                timestamp=float(d["timestamps"][j]),
                intrinsics=d["intrinsics"],
                camera_pose=d["camera_poses"][j],
                image_size=(w, h),
                index=j,
            )

    def object_infos(self) -> dict[int, ObjectInfo]:
        """ObjectInfo (mesh, symmetry) per object id."""
        meshes = _read_objects(self.folder)
        out = {}
        for oid, name in zip(self._load()["object_ids"], self.object_names):
            meta = self._objects_meta[name]
            v, f = meshes[name]
            out[int(oid)] = ObjectInfo(name, v, f, Symmetry.from_dict(meta["symmetry"]))
        return out

    def truth(self) -> SequenceTruth:
        """Per-frame ground truth; targets follow G_k^j = T_o^j (T_o^0)^-1 G_k^0."""
        from tracking_zoo.objects.references import contacts_in_camera

        d = self._load()
        refs = self.references
        ids = d["object_ids"]
        poses = d["object_poses"]
        rows = {int(o): k for k, o in enumerate(ids)}
        ref_obj = refs.object_ids
        ref_rows = np.array([rows[int(o)] for o in ref_obj], dtype=np.int64)
        g0 = refs.poses
        T0_inv = invert_pose(poses[0][ref_rows]) if len(refs) else np.zeros((0, 4, 4))
        frames = []
        for j in range(self.num_frames):
            moved = poses[j][ref_rows] @ T0_inv @ g0 if len(refs) else np.zeros((0, 4, 4))
            targets = refs.with_poses(moved) if len(refs) else refs
            pose_map = {int(o): poses[j][k] for k, o in enumerate(ids)}
            frames.append(
                FrameTruth(
                    object_ids=ids.copy(),
                    object_poses=poses[j].copy(),
                    point_object_ids=d["point_object_ids"][j].astype(np.int64),
                    targets=targets,
                    presence=d["presence"][j].copy(),
                    contacts=contacts_in_camera(d["contacts"], ref_obj, pose_map),
                )
            )
        return SequenceTruth(frames=frames, objects=self.object_infos())

    def moving_ids(self) -> set[int]:
        """Ids of the objects that move in this sequence."""
        d = self._load()
        return {int(o) for o, m in zip(d["object_ids"], d["moving"]) if m}

    def scene_grasps(self, j: int, max_mu: float | None = None, with_cloud: bool = True):
        """Scene-level dense grasp labels of frame j (camera frame), from tracking_zoo.objects.

        Rebuilds the objects from the split's object set (checked against the stored mesh
        hashes) and calls ``scene_grasps`` with frame j's poses and, by default, its cloud.
        """
        from .objects_io import scene_objects_for

        from tracking_zoo.objects.scene_labels import scene_grasps

        d = self._load()
        objs = scene_objects_for(read_manifest(self.folder), str(self.folder / MANIFEST), d["object_ids"],
                                 self.object_names, d["object_poses"][j])
        cloud = d["points"][j].astype(np.float64) * POINT_SCALE if with_cloud else None
        return scene_grasps(objs, d["camera_poses"][j], cloud=cloud, max_mu=max_mu)

    def __repr__(self) -> str:
        return f"MovingSynthSequence({self.split}/{self.name}, {self.num_frames} frames)"


_objects_cache: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]] = {}


def _read_objects(folder: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    key = str(folder.resolve())
    if key not in _objects_cache:
        manifest = read_manifest(folder)
        raw = read_npz(folder / "objects.npz", {}, manifest.get("objects_sha256"))
        out = {}
        for name in manifest["objects"]:
            try:
                out[name] = (raw[f"{name}.vertices"].astype(np.float64), raw[f"{name}.faces"].astype(np.int64))
            except KeyError:
                raise DataError(f"{folder / 'objects.npz'}: mesh of object '{name}' is missing") from None
        _objects_cache[key] = out
    return _objects_cache[key]


def open_split(folder: Path, split: str) -> list[MovingSynthSequence]:
    """The sequences of a generated split folder, in manifest order (loaded lazily)."""
    manifest = read_manifest(folder)
    if manifest["dataset"] != "moving_synth":
        raise DataError(f"{folder / MANIFEST}: dataset is '{manifest['dataset']}', not 'moving_synth'")
    return [MovingSynthSequence(folder, split, entry, manifest["objects"]) for entry in manifest["sequences"]]
