"""Reading GraspNet-1Billion files into tracking-zoo's frame and ground-truth types."""

from __future__ import annotations

import functools
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from tracking_zoo.errors import ConfigError, DataError, DataWarning
from tracking_zoo.frames import Frame, FrameTruth, ObjectInfo, SequenceTruth
from tracking_zoo.geometry import invert_pose, make_pose
from tracking_zoo.grasps import GraspGroup, nearest_rotations
from tracking_zoo.paths import resolve_path

NUM_VIEWS = 256
WORKSPACE_OUTLIER = 0.02  # m around the objects' bounding box in the table frame (graspnet-baseline)
CLOUD_GATE = 0.01  # m: a reference's centre must lie this close to an observed point
META_KEYS = ("poses", "cls_indexes", "intrinsic_matrix", "factor_depth")
PUBLISHED_VIEWS = 7  # views per sequence of the published layout: 1 + 15k + i, i = 0..6
PUBLISHED_STEP = 15
PUBLISHED_MAX_SEQUENCES = 17
PUBLISHED_MAX_MU = 1.2  # the force-closure check's largest friction coefficient
PUBLISHED_TOP = 50  # best grasps kept after NMS before the final sort


def data_root(cfg) -> Path:
    """The configured root folder; DataError if it does not exist."""
    root = resolve_path(cfg.root, base=Path.cwd())
    if not root.is_dir():
        raise DataError(f"graspnet1b root {root} does not exist (set dataset.root)")
    return root


def scene_ids(cfg, split: str) -> list[int]:
    """Scene ids of a split from ``cfg.splits[split] = [first, last]``."""
    if split not in cfg.splits:
        raise ConfigError(f"graspnet1b has no split '{split}'; configured: {', '.join(cfg.splits)}")
    rng = list(cfg.splits[split])
    if len(rng) != 2 or rng[0] > rng[1]:
        raise ConfigError(f"dataset.splits.{split} must be [first_scene, last_scene], got {rng}")
    return list(range(int(rng[0]), int(rng[1]) + 1))


def camera_folder(root: Path, scene: int, camera: str) -> Path:
    """``scenes/scene_XXXX/<camera>/``."""
    return root / "scenes" / f"scene_{scene:04d}" / camera


def sequence_views(cfg) -> list[list[int]]:
    """The views of each sequence of a scene: the published layout's ``[1 + 15k + i for i < 7]``
    for k < ``sequences_per_scene``, or one sequence ``start + stride * i`` for i < ``frames``."""
    if cfg.layout not in ("published", "scenes"):
        raise ConfigError(f"dataset.layout must be 'published' or 'scenes', got '{cfg.layout}'")
    if cfg.references not in ("published", "labels"):
        raise ConfigError(f"dataset.references must be 'published' or 'labels', got '{cfg.references}'")
    if cfg.layout == "published":
        n = int(cfg.sequences_per_scene)
        if not 1 <= n <= PUBLISHED_MAX_SEQUENCES:
            raise ConfigError(f"dataset.sequences_per_scene must be in 1..{PUBLISHED_MAX_SEQUENCES}, got {n}")
        return [[1 + PUBLISHED_STEP * k + i for i in range(PUBLISHED_VIEWS)] for k in range(n)]
    last = cfg.start + cfg.stride * (cfg.frames - 1)
    if cfg.frames < 1 or cfg.stride < 1 or cfg.start < 0 or last >= NUM_VIEWS:
        raise ConfigError(f"graspnet1b: views start={cfg.start}, stride={cfg.stride}, frames={cfg.frames} leave 0..{NUM_VIEWS - 1}")
    return [[cfg.start + cfg.stride * i for i in range(cfg.frames)]]


def _ranges(ids: list[int]) -> str:
    """``100-103, 107`` for [100, 101, 102, 103, 107]."""
    out, start = [], None
    for k, i in enumerate(ids):
        if start is None:
            start = i
        if k + 1 == len(ids) or ids[k + 1] != i + 1:
            out.append(f"{start}" if start == i else f"{start}-{i}")
            start = None
    return ", ".join(out)


def present_scenes(cfg, split: str) -> list[int]:
    """The scene ids of a split whose camera folder is in the copy; a DataWarning names those
    missing (a partial download), a DataError when none is there."""
    root = data_root(cfg)
    ids = scene_ids(cfg, split)
    present = [s for s in ids if camera_folder(root, s, cfg.camera).is_dir()]
    missing = [s for s in ids if s not in present]
    if not present:
        raise DataError(f"graspnet1b split '{split}': none of its scenes ({_ranges(ids)}) has a folder "
                        f"{root / 'scenes'}/scene_XXXX/{cfg.camera}")
    if missing:
        warnings.warn(f"graspnet1b split '{split}': {len(missing)} of its {len(ids)} scenes are not in {root / 'scenes'} "
                      f"(scenes {_ranges(missing)}); reading the {len(present)} present", DataWarning, stacklevel=2)
    return present


def check_split(cfg, split: str) -> Path:
    """Check every present scene folder of a split (:func:`present_scenes`) and the first view of
    each sequence; return the root."""
    if cfg.camera not in ("realsense", "kinect"):
        raise ConfigError(f"dataset.camera must be 'realsense' or 'kinect', got '{cfg.camera}'")
    root = data_root(cfg)
    firsts = [views[0] for views in sequence_views(cfg)]
    for scene in present_scenes(cfg, split):
        folder = camera_folder(root, scene, cfg.camera)
        for name in ("camK.npy", "camera_poses.npy", "cam0_wrt_table.npy"):
            if not (folder / name).is_file():
                raise DataError(f"{folder / name}: missing")
        for view in firsts:
            for sub, ext in (("rgb", "png"), ("depth", "png"), ("label", "png"), ("meta", "mat")):
                path = folder / sub / f"{view:04d}.{ext}"
                if not path.is_file():
                    raise DataError(f"{path}: missing")
    return root


def split_sequences(cfg, split: str) -> list[GraspNetSequence]:
    """The split's sequences: per scene, one per entry of :func:`sequence_views`."""
    root = check_split(cfg, split)
    layouts = sequence_views(cfg)
    with warnings.catch_warnings():  # check_split has named the missing scenes
        warnings.simplefilter("ignore", DataWarning)
        scenes = present_scenes(cfg, split)
    return [GraspNetSequence(cfg, root, scene, split, views if cfg.layout == "published" else None)
            for scene in scenes for views in layouts]


def published_references(cands: GraspGroup, near: np.ndarray, num: int) -> np.ndarray:
    """Indices into ``cands`` (camera frame, score = 1.1 - mu) of ``num`` references by the published
    recipe: near the observed cloud, NMS (3 cm, 30 deg), the PUBLISHED_TOP best, then sorted by
    descending mu (the published sort of graspnetAPI scores) and the first ``num`` taken, the best
    repeated when fewer remain. Empty when no candidate is near the cloud."""
    from tracking_zoo.geometry import nms_indices

    idx = np.nonzero(near)[0]
    if idx.size == 0:
        return idx
    order = idx[np.argsort(-cands.scores[idx], kind="stable")][: 100 * PUBLISHED_TOP]  # NMS keeps the best first
    kept = order[nms_indices(cands.scores[order], cands.translations[order], cands.rotation_matrices[order])]
    top = kept[:PUBLISHED_TOP]
    mu = 1.1 - cands.scores[top]
    chosen = top[np.argsort(-mu, kind="stable")][:num]
    if len(chosen) < num:
        chosen = np.concatenate([chosen, np.full(num - len(chosen), chosen[0])])
    return chosen


# -- file readers -------------------------------------------------------------
def read_png(path: Path) -> np.ndarray:
    """A PNG as an array (uint8 RGB (H, W, 3), or uint16 / uint8 (H, W)); DataError naming the file."""
    from PIL import Image

    if not path.is_file():
        raise DataError(f"{path}: missing")
    try:
        with Image.open(path) as im:
            return np.array(im)
    except Exception as exc:  # PIL raises several types for broken files
        raise DataError(f"{path}: cannot read image ({type(exc).__name__}: {exc})") from None


def read_npy(path: Path, shape: tuple[int, ...]) -> np.ndarray:
    """A .npy of the given shape as float64."""
    try:
        a = np.load(path, allow_pickle=False)
    except Exception as exc:
        raise DataError(f"{path}: cannot read ({type(exc).__name__}: {exc})") from None
    if a.shape != shape:
        raise DataError(f"{path}: shape {a.shape}, expected {shape}")
    return a.astype(np.float64)


def read_poses(path: Path, needed: int) -> np.ndarray:
    """``camera_poses.npy``: (n, 4, 4) float64 with n >= ``needed`` (a partial copy may hold fewer
    than the full NUM_VIEWS views)."""
    try:
        a = np.load(path, allow_pickle=False)
    except Exception as exc:
        raise DataError(f"{path}: cannot read ({type(exc).__name__}: {exc})") from None
    if a.ndim != 3 or a.shape[1:] != (4, 4) or len(a) < needed:
        raise DataError(f"{path}: shape {a.shape}, expected (n, 4, 4) with n >= {needed} (one pose per view, "
                        f"up to the last view read)")
    return a.astype(np.float64)


def read_meta(path: Path) -> dict[str, np.ndarray]:
    """``meta/NNNN.mat``: poses (3, 4, n), cls_indexes (n,) int64, intrinsic_matrix (3, 3), factor_depth."""
    import scipy.io

    if not path.is_file():
        raise DataError(f"{path}: missing")
    try:
        m = scipy.io.loadmat(path)
    except Exception as exc:
        raise DataError(f"{path}: cannot read ({type(exc).__name__}: {exc})") from None
    for key in META_KEYS:
        if key not in m:
            raise DataError(f"{path}: key '{key}' is missing")
    cls = np.asarray(m["cls_indexes"]).reshape(-1).astype(np.int64)
    poses = np.asarray(m["poses"], dtype=np.float64)
    if poses.ndim == 2:
        poses = poses[:, :, None]
    if poses.shape != (3, 4, len(cls)):
        raise DataError(f"{path}: 'poses' has shape {poses.shape}, expected (3, 4, {len(cls)})")
    K = np.asarray(m["intrinsic_matrix"], dtype=np.float64)
    if K.shape != (3, 3):
        raise DataError(f"{path}: 'intrinsic_matrix' has shape {K.shape}, expected (3, 3)")
    return {"poses": poses, "cls_indexes": cls, "intrinsic_matrix": K, "factor_depth": float(np.asarray(m["factor_depth"]).reshape(-1)[0])}


def read_npz(path: Path, keys: tuple[str, ...]) -> dict[str, np.ndarray]:
    """An .npz with the given keys; DataError naming the file and key."""
    if not path.is_file():
        raise DataError(f"{path}: missing")
    try:
        with np.load(path, allow_pickle=False) as z:
            out = {k: z[k] for k in z.files}
    except Exception as exc:
        raise DataError(f"{path}: cannot read ({type(exc).__name__}: {exc})") from None
    for key in keys:
        if key not in out:
            raise DataError(f"{path}: key '{key}' is missing")
    return out


@functools.lru_cache(maxsize=64)
def read_model(root: Path, obj: int):
    """``models/XXX/`` mesh (nontextured.ply, else textured.obj or any .ply/.obj) as a trimesh."""
    import trimesh

    folder = root / "models" / f"{obj:03d}"
    for name in ("nontextured.ply", "textured.obj"):
        if (folder / name).is_file():
            path = folder / name
            break
    else:
        found = sorted(folder.glob("*.ply")) + sorted(folder.glob("*.obj")) if folder.is_dir() else []
        if not found:
            raise DataError(f"{folder}: no model mesh (nontextured.ply or textured.obj)")
        path = found[0]
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as exc:
        raise DataError(f"{path}: cannot read mesh ({type(exc).__name__}: {exc})") from None
    if len(getattr(mesh, "faces", [])) == 0:
        raise DataError(f"{path}: holds no triangles")
    return mesh


# -- grasp labels (graspnetAPI's convention) -------------------------------------
def fibonacci_views(n: int) -> np.ndarray:
    """(n, 3) graspnetAPI template views: z = (2i + 1)/n - 1 on the unit sphere, golden-angle azimuth."""
    phi = (np.sqrt(5) - 1) / 2
    i = np.arange(n)
    z = (2 * i + 1) / n - 1
    r = np.sqrt(1 - z**2)
    return np.stack([r * np.cos(2 * np.pi * i * phi), r * np.sin(2 * np.pi * i * phi), z], axis=1)


def viewpoint_to_matrix(towards: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations with approach x = towards (N, 3), turned by angle (N,) about it (graspnetAPI)."""
    x = towards / np.linalg.norm(towards, axis=1, keepdims=True)
    y = np.stack([-x[:, 1], x[:, 0], np.zeros(len(x))], axis=1)
    flat = np.linalg.norm(y, axis=1) == 0
    y[flat] = [0.0, 1.0, 0.0]
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    z = np.cross(x, y)
    R2 = np.stack([x, y, z], axis=-1)
    c, s = np.cos(angle), np.sin(angle)
    R1 = np.zeros((len(x), 3, 3))
    R1[:, 0, 0] = 1
    R1[:, 1, 1], R1[:, 1, 2], R1[:, 2, 1], R1[:, 2, 2] = c, -s, s, c
    return R2 @ R1


def object_grasps(label: dict, collision: np.ndarray | None, obj_id: int, max_mu: float, limit: int,
                  rng: np.random.Generator, path: Path) -> GraspGroup:
    """Feasible collision-free grasps of one object (object frame), at most ``limit`` drawn at random."""
    points = np.asarray(label["points"], np.float64)
    offsets = np.asarray(label["offsets"], np.float64)
    scores = np.asarray(label["scores"], np.float64)
    if offsets.ndim != 5 or offsets.shape[-1] != 3 or offsets.shape[:4] != scores.shape or scores.shape[0] != len(points):
        raise DataError(f"{path}: inconsistent shapes points {points.shape}, offsets {offsets.shape}, scores {scores.shape}")
    ok = (scores > 0) & (scores <= max_mu)
    if collision is not None:
        if collision.shape != scores.shape:
            raise DataError(f"{path}: collision label of object {obj_id} has shape {collision.shape}, expected {scores.shape}")
        ok &= ~collision.astype(bool)
    idx = np.argwhere(ok)
    if len(idx) > limit:
        idx = idx[np.sort(rng.choice(len(idx), limit, replace=False))]
    views = fibonacci_views(scores.shape[1])
    p, v, a, d = idx.T
    off = offsets[p, v, a, d]
    R = viewpoint_to_matrix(-views[v], off[:, 0])
    return GraspGroup.from_parts(R, points[p], scores=1.1 - scores[p, v, a, d], widths=off[:, 2],
                                 depths=off[:, 1], heights=0.02, object_ids=obj_id)


def workspace_mask(cloud_table: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """graspnet-baseline's workspace: the objects' bounding box in the table frame plus 2 cm."""
    obj = cloud_table[seg > 0]
    if len(obj) == 0:
        return np.ones(len(cloud_table), bool)
    lo, hi = obj.min(0) - WORKSPACE_OUTLIER, obj.max(0) + WORKSPACE_OUTLIER
    return np.all((cloud_table >= lo) & (cloud_table <= hi), axis=1)


class GraspNetSequence:
    """Consecutive views of one GraspNet-1Billion scene and camera (the Sequence protocol)."""

    def __init__(self, cfg, root: Path, scene: int, split: str, views: list[int] | None = None) -> None:
        self.cfg = cfg
        self.root = root
        self.scene = scene
        self.split = split
        self.published = views is not None  # published layout: named after its first view
        self.name = f"scene_{scene:04d}_{cfg.camera}" + (f"_{views[0]:04d}" if self.published else "")
        self.folder = camera_folder(root, scene, cfg.camera)
        self.views = list(views) if self.published else [cfg.start + cfg.stride * i for i in range(cfg.frames)]
        self._cache: dict = {}

    @property
    def num_frames(self) -> int:
        """Number of views in the sequence."""
        return len(self.views)

    def _camera_poses(self) -> np.ndarray:
        if "cams" not in self._cache:
            poses = read_poses(self.folder / "camera_poses.npy", max(self.views) + 1)
            align = read_npy(self.folder / "cam0_wrt_table.npy", (4, 4))
            self._cache["cams"] = np.einsum("ij,njk->nik", align, poses)  # table-from-camera per view
        return self._cache["cams"]

    def _view(self, j: int) -> dict:
        """Cloud (sampled), colours, ids, meta and depth of the j-th view of the sequence."""
        key = ("view", j)
        if key in self._cache:
            return self._cache[key]
        view = self.views[j]
        f = self.folder
        rgb = read_png(f / "rgb" / f"{view:04d}.png")
        depth_raw = read_png(f / "depth" / f"{view:04d}.png")
        label = read_png(f / "label" / f"{view:04d}.png")
        meta = read_meta(f / "meta" / f"{view:04d}.mat")
        if rgb.ndim != 3 or rgb.shape[:2] != depth_raw.shape or label.shape != depth_raw.shape:
            raise DataError(f"{f}: view {view:04d} rgb {rgb.shape}, depth {depth_raw.shape}, label {label.shape} do not agree")
        H, W = depth_raw.shape
        K = meta["intrinsic_matrix"]
        depth = depth_raw.astype(np.float64) / meta["factor_depth"]
        u, v = np.meshgrid(np.arange(W), np.arange(H))
        rays = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u, dtype=np.float64)], -1).reshape(-1, 3)
        d = depth.reshape(-1)
        valid = d > 0
        cam_pose = self._camera_poses()[view]
        pts = rays[valid] * d[valid, None]
        seg = label.reshape(-1)[valid].astype(np.int64)
        table = pts @ cam_pose[:3, :3].T + cam_pose[:3, 3]
        keep = workspace_mask(table, seg)
        pts, seg = pts[keep], seg[keep]
        cols = rgb[..., :3].reshape(-1, 3)[valid][keep].astype(np.float32) / 255.0
        if len(pts) == 0:
            raise DataError(f"{f / 'depth' / f'{view:04d}.png'}: no valid depth in the workspace")
        rng = np.random.default_rng([self.cfg.seed, self.scene, view])
        n = int(self.cfg.num_points)
        if len(pts) >= n:
            pick = rng.choice(len(pts), n, replace=False)
        else:
            pick = np.concatenate([np.arange(len(pts)), rng.choice(len(pts), n - len(pts), replace=True)])
        out = {"points": pts[pick], "colors": cols[pick], "ids": seg[pick], "meta": meta, "depth": depth,
               "rays": rays, "K": K, "size": (W, H), "camera_pose": cam_pose}
        self._cache[key] = out
        return out

    def frames(self) -> Iterator[Frame]:
        """The views as observations."""
        for j in range(self.num_frames):
            v = self._view(j)
            yield Frame(points=v["points"], colors=v["colors"], timestamp=float(j), intrinsics=v["K"],
                        camera_pose=_orthonormal(v["camera_pose"]), image_size=v["size"], index=j)

    def _poses(self, j: int) -> tuple[np.ndarray, np.ndarray]:
        meta = self._view(j)["meta"]
        P = np.moveaxis(meta["poses"], 2, 0)
        return meta["cls_indexes"].copy(), _orthonormal(np.stack([make_pose(p[:, :3], p[:, 3]) for p in P]))

    @property
    def references(self) -> GraspGroup:
        """Reference grasps in the first view (track ids 0..R-1)."""
        return self._references()[0]

    def _references(self) -> tuple[GraspGroup, np.ndarray]:
        if "refs" in self._cache:
            return self._cache["refs"]
        from scipy.spatial import cKDTree

        from tracking_zoo.objects.references import choose_references, contacts_in_object_frame

        ids, poses = self._poses(0)
        coll_path = self.root / "collision_label" / f"scene_{self.scene:04d}" / "collision_labels.npz"
        order = self._collision_order(ids)
        coll = read_npz(coll_path, tuple(f"arr_{order[int(o)]}" for o in ids))
        published = self.cfg.references == "published"
        rng = np.random.default_rng([self.cfg.seed, self.scene, 7] + ([self.views[0]] if self.published else []))
        max_mu = PUBLISHED_MAX_MU if published else float(self.cfg.reference_max_mu)
        cands, contacts = [], []
        for k, oid in enumerate(ids):
            path = self.root / "grasp_label" / f"{oid - 1:03d}_labels.npz"
            label = read_npz(path, ("points", "offsets", "scores"))
            g = object_grasps(label, coll[f"arr_{order[int(oid)]}"], int(oid), max_mu,
                              int(self.cfg.max_candidates_per_object), rng, path)
            if len(g) == 0:
                continue
            contacts.append(contacts_in_object_frame(g, read_model(self.root, int(oid) - 1)))
            cands.append(g.transform(poses[k]))
        if not cands:
            raise DataError(f"{self.folder}: no feasible grasp labels for the objects of view {self.views[0]:04d}")
        cands_g = GraspGroup.concat(cands)
        contacts_obj = np.concatenate(contacts)
        v0 = self._view(0)
        near = cKDTree(v0["points"]).query(cands_g.translations)[0] <= CLOUD_GATE
        if published:
            pick = published_references(cands_g, near, int(self.cfg.num_references))
            if len(pick) == 0:
                raise DataError(f"{self.folder}: no feasible grasp label near the cloud of view {self.views[0]:04d}")
        else:
            cam_contacts = self._contacts_cam(contacts_obj, cands_g.object_ids, ids, poses)
            present = near & self._presence(cam_contacts, v0)
            pick = choose_references(cands_g, present, {int(o) for o in ids}, rng, int(self.cfg.num_references))
        refs = cands_g[pick].with_columns(track_ids=np.arange(len(pick), dtype=np.int64))
        self._cache["refs"] = (refs, contacts_obj[pick])
        return self._cache["refs"]

    def _collision_order(self, ids: np.ndarray) -> dict[int, int]:
        """Index i of ``arr_i`` in collision_labels.npz for each object id (cls index).

        GraspNet orders the arrays as ``scenes/scene_XXXX/object_id_list.txt`` (0-based object ids);
        without that file, the order of ``cls_indexes`` in the first view's meta is used.
        """
        listing = self.folder.parent / "object_id_list.txt"
        if not listing.is_file():
            return {int(o): k for k, o in enumerate(ids)}
        try:
            listed = [int(x) for x in listing.read_text().split()]
        except ValueError:
            raise DataError(f"{listing}: expected whitespace-separated integer object ids") from None
        missing = [int(o) - 1 for o in ids if int(o) - 1 not in listed]
        if missing:
            raise DataError(f"{listing}: objects {missing} of the meta files are not listed")
        return {int(o): listed.index(int(o) - 1) for o in ids}

    @staticmethod
    def _presence(contacts_cam: np.ndarray, view: dict) -> np.ndarray:
        """Presence (docs/definitions.md) on recorded depth (no noise-free render exists for real data)."""
        from tracking_zoo.objects.references import hits_from_depth, presence

        hits = hits_from_depth(contacts_cam.reshape(-1, 3), view["depth"], view["K"]).reshape(-1, 2)
        return presence(contacts_cam, hits, view["K"], view["size"])

    @staticmethod
    def _contacts_cam(contacts_obj: np.ndarray, obj_of: np.ndarray, ids: np.ndarray, poses: np.ndarray) -> np.ndarray:
        from tracking_zoo.objects.references import contacts_in_camera

        return contacts_in_camera(contacts_obj, obj_of, {int(o): p for o, p in zip(ids, poses)})

    def truth(self) -> SequenceTruth:
        """Poses, per-point ids, moved references and their presence per view."""
        refs, contacts_obj = self._references()
        ids0, poses0 = self._poses(0)
        rows0 = {int(o): k for k, o in enumerate(ids0)}
        frames = []
        for j in range(self.num_frames):
            ids, poses = self._poses(j)
            rows = {int(o): k for k, o in enumerate(ids)}
            moved = np.stack([poses[rows[int(o)]] @ invert_pose(poses0[rows0[int(o)]]) @ g
                              for o, g in zip(refs.object_ids, refs.poses)]) if len(refs) else np.zeros((0, 4, 4))
            targets = refs.with_poses(moved) if len(refs) else refs
            cam = self._contacts_cam(contacts_obj, refs.object_ids, ids, poses)
            v = self._view(j)
            frames.append(FrameTruth(object_ids=ids, object_poses=poses, point_object_ids=v["ids"], targets=targets,
                                     presence=self._presence(cam, v), contacts=cam))
        objects = {}
        for o in ids0:
            mesh = read_model(self.root, int(o) - 1)
            objects[int(o)] = ObjectInfo(f"{int(o) - 1:03d}", np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64))
        return SequenceTruth(frames=frames, objects=objects)

    def __repr__(self) -> str:
        return f"GraspNetSequence({self.name}, {self.num_frames} views)"


def _orthonormal(T: np.ndarray) -> np.ndarray:
    """Poses (..., 4, 4) stored in float32 with their rotations projected onto the nearest rotations."""
    T = np.array(T, dtype=np.float64)
    T[..., :3, :3] = nearest_rotations(T[..., :3, :3].reshape(-1, 3, 3)).reshape(T[..., :3, :3].shape)
    return T
