"""Generation of sequences and splits: scene sampling -> motion -> rendering -> ground truth -> files."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import shutil
import tempfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracking_zoo.errors import ConfigError, DataError
from tracking_zoo.geometry import invert_pose
from tracking_zoo.grasps import GraspGroup

from . import storage
from .camera import intrinsics, look_at
from .collision import Collider
from .motion import MotionSettings, camera_path, init_bodies, place, simulate
from .references import choose_references, contacts_in_object_frame, presence
from .render import NoiseSettings, Renderer, make_cloud, sensor_noise

MAX_ATTEMPTS = 12
IDENTICAL_MAX_GAP = 0.02  # m: copies in an identical scene must pass at least this close


def cfg_dict(cfg) -> dict:
    """Plain dict of a Config (dataclass instance or OmegaConf node)."""
    if dataclasses.is_dataclass(cfg):
        return dataclasses.asdict(cfg)
    from omegaconf import OmegaConf

    return OmegaConf.to_container(cfg, resolve=True)


def split_config(cfg, split: str) -> dict:
    """The split's settings as a dict; ConfigError listing the known splits if unknown."""
    splits = cfg_dict(cfg)["splits"]
    if split not in splits:
        raise ConfigError(f"moving_synth has no split '{split}'; configured splits: {', '.join(splits)}")
    sc = splits[split]
    if sc["scene_type"] not in ("mixed", "identical"):
        raise ConfigError(f"dataset.splits.{split}.scene_type must be 'mixed' or 'identical', got '{sc['scene_type']}'")
    if sc["sequences"] < 1 or sc["frames"] < 2:
        raise ConfigError(f"dataset.splits.{split}: needs sequences >= 1 and frames >= 2")
    if not 1 <= sc["min_objects"] <= sc["max_objects"]:
        raise ConfigError(f"dataset.splits.{split}: needs 1 <= min_objects <= max_objects")
    return sc


def split_hash(cfg, split: str, mesh_hashes: dict[str, str]) -> str:
    """12 hex chars identifying what a split's bytes depend on: format, settings, split, meshes."""
    d = cfg_dict(cfg)
    d.pop("splits")
    key = {"format_version": storage.FORMAT_VERSION, "config": d, "split": split_config(cfg, split), "meshes": mesh_hashes}
    return hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:12]


def sequence_rng(seed: int, split: str, index: int, attempt: int) -> np.random.Generator:
    """The random stream of one attempt at one sequence (independent of every other)."""
    return np.random.default_rng([int(seed), zlib.crc32(split.encode()), index, attempt])


@dataclass
class Scene:
    """A sampled scene: chosen models (one per object id 1..K), who moves, camera placement."""

    models: list
    moving: list[bool]
    eye: np.ndarray
    target: np.ndarray
    camera_moving: bool
    identical: bool


def sample_scene(cfg, sc: dict, models: list, rng: np.random.Generator) -> Scene:
    """Draw the objects, the still/moving flags and the camera of one sequence."""
    n = int(rng.integers(sc["min_objects"], sc["max_objects"] + 1))
    identical = sc["scene_type"] == "identical"
    if identical:
        n = max(n, 2)
        chosen = [models[int(rng.integers(len(models)))]] * n
    else:
        idx = rng.choice(len(models), size=n, replace=n > len(models))
        chosen = [models[int(i)] for i in idx]
    moving = [True] * n
    if n >= 2 and not identical:
        moving = [bool(rng.random() >= cfg.still_prob) for _ in range(n)]
        if not any(moving):
            moving[int(rng.integers(n))] = True
    elif identical and n >= 3 and rng.random() < cfg.still_prob:
        moving[int(rng.integers(n))] = False
    wrist = rng.random() < 0.4
    elevation = np.deg2rad(rng.uniform(72, 85) if wrist else rng.uniform(50, 75))
    distance = rng.uniform(0.38, 0.5) if wrist else rng.uniform(0.42, 0.6)
    azimuth = rng.uniform(-np.pi, np.pi)
    target = np.array([rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), 0.03])
    eye = target + distance * np.array(
        [np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth), np.sin(elevation)]
    )
    camera_moving = bool(rng.random() < (0.7 if wrist else cfg.camera_motion_prob * 0.6))
    return Scene(chosen, moving, eye, target, camera_moving, identical)


def motion_settings(cfg, identical: bool) -> MotionSettings:
    """The motion model's settings from a Config."""
    return MotionSettings(
        fps=float(cfg.fps),
        min_speed=float(cfg.min_speed),
        max_speed=float(cfg.max_speed),
        min_rot_speed=np.deg2rad(cfg.min_rot_speed_deg),
        max_rot_speed=np.deg2rad(cfg.max_rot_speed_deg),
        max_tilt=np.deg2rad(cfg.max_tilt_deg),
        lift_prob=float(cfg.lift_prob),
        attract=identical,
    )


def noise_settings(cfg) -> NoiseSettings:
    """The sensor model's settings from a Config."""
    return NoiseSettings(enabled=bool(cfg.depth_noise), edge_dropout=float(cfg.edge_dropout), holes=float(cfg.holes_per_frame))


@dataclass
class Motion:
    """Simulated motion: world-from-object (T, K, 4, 4), world-from-camera (T, 4, 4), smallest clearance (m)."""

    world_poses: np.ndarray
    camera_poses: np.ndarray
    min_clearance: float


def simulate_scene(cfg, scene: Scene, num_frames: int, rng: np.random.Generator) -> Motion:
    """Place the objects and run their motion and the camera's. RuntimeError if no layout fits."""
    meshes = [m.mesh for m in scene.models]
    collider = Collider(meshes, seed=int(rng.integers(2**31)))
    settings = motion_settings(cfg, scene.identical)
    bodies = init_bodies(meshes, scene.moving, rng, settings)
    place(bodies, collider, rng, radius=0.08 if scene.identical else 0.17)
    poses, gap = simulate(bodies, collider, num_frames, rng, settings)
    eyes = camera_path(scene.eye, scene.camera_moving, num_frames, float(cfg.fps), float(cfg.max_camera_speed), rng)
    cams = np.stack([look_at(e, scene.target) for e in eyes])
    return Motion(poses, cams, gap)


def quantize_points(points: np.ndarray) -> np.ndarray:
    """(N, 3) float -> int16 in units of storage.POINT_SCALE (the stored form)."""
    q = np.round(np.asarray(points, np.float64) / storage.POINT_SCALE)
    return np.clip(q, -32767, 32767).astype(np.int16)


def generate_sequence(cfg, split: str, index: int, models: list, annotate_fn=None, with_references: bool = True) -> tuple[dict, dict]:
    """Generate one sequence; return (arrays for storage.SEQUENCE_KEYS, manifest entry).

    ``annotate_fn(model) -> ObjectAnnotation`` provides the dense labels the references are chosen
    from; with ``with_references=False`` (training stream) no labels are needed and no references made.
    Scenes that cannot be laid out, give fewer than ``num_references`` usable references, too few on
    moving objects, or (identical scenes) copies that never pass within 2 cm are redrawn.
    """
    sc = split_config(cfg, split)
    T = int(sc["frames"])
    W, H = int(cfg.width), int(cfg.height)
    K = intrinsics(W, H, float(cfg.fov_deg))
    noise = noise_settings(cfg)
    last_reason = ""
    for attempt in range(MAX_ATTEMPTS):
        rng = sequence_rng(cfg.seed, split, index, attempt)
        scene = sample_scene(cfg, sc, models, rng)
        try:
            motion = simulate_scene(cfg, scene, T, rng)
        except RuntimeError as exc:
            last_reason = str(exc)
            continue
        if scene.identical and motion.min_clearance > IDENTICAL_MAX_GAP:
            last_reason = f"identical copies never came within {IDENTICAL_MAX_GAP * 100:.0f} cm"
            continue
        ids = np.arange(1, len(scene.models) + 1, dtype=np.int64)
        renderer = Renderer(scene.models, list(ids), K, W, H)
        cam_poses = motion.camera_poses
        obj_cam = np.stack([invert_pose(cam_poses[j]) @ motion.world_poses[j] for j in range(T)])
        render0 = renderer.render(motion.world_poses[0], cam_poses[0])
        frames = [_observe(renderer, render0, cam_poses[0], cfg, noise, rng)]
        refs = GraspGroup.empty()
        contacts = np.zeros((0, 2, 3))
        if with_references:
            chosen = _references(cfg, scene, ids, obj_cam[0], cam_poses[0], frames[0][0], render0, renderer, annotate_fn, rng)
            if chosen is None:
                last_reason = "too few usable reference grasps"
                continue
            refs, contacts = chosen
        pres = np.zeros((T, len(refs)), bool)
        pres[0] = _presence(refs, contacts, obj_cam[0], ids, render0, renderer)
        for j in range(1, T):
            r = renderer.render(motion.world_poses[j], cam_poses[j])
            frames.append(_observe(renderer, r, cam_poses[j], cfg, noise, rng))
            pres[j] = _presence(refs, contacts, obj_cam[j], ids, r, renderer)
        arrays = {
            "points": np.stack([f[0] for f in frames]),
            "colors": np.stack([f[1] for f in frames]),
            "point_object_ids": np.stack([f[2] for f in frames]).astype(np.uint8),
            "timestamps": np.arange(T, dtype=np.float64) / float(cfg.fps),
            "camera_poses": cam_poses.astype(np.float64),
            "intrinsics": K.astype(np.float64),
            "image_size": np.array([W, H], dtype=np.int64),
            "object_ids": ids,
            "object_poses": obj_cam.astype(np.float64),
            "moving": np.array(scene.moving, dtype=bool),
            "references": refs.array.astype(np.float64),
            "contacts": contacts.astype(np.float64),
            "presence": pres,
        }
        entry = {
            "name": f"{split}_{index:04d}",
            "num_frames": T,
            "object_names": [m.name for m in scene.models],
            "scene_type": sc["scene_type"],
            "camera_moving": scene.camera_moving,
            "min_clearance_m": round(float(motion.min_clearance), 6),
            "attempt": attempt,
        }
        return arrays, entry
    raise DataError(
        f"moving_synth split '{split}', sequence {index}: no valid scene after {MAX_ATTEMPTS} attempts ({last_reason}); "
        "the object set may be too small or too hard to grasp"
    )


def _observe(renderer: Renderer, r, camera_pose: np.ndarray, cfg, noise: NoiseSettings, rng) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Noisy, cropped, sampled cloud in its stored form: int16 points, uint8 colours, object ids."""
    depth = sensor_noise(r, renderer.rays_cam, noise, rng)
    pts, cols, ids = make_cloud(depth, r, renderer, camera_pose, int(cfg.num_points), rng, noise.color_sigma if noise.enabled else 0.0)
    return quantize_points(pts), (cols * 255 + 0.5).astype(np.uint8), ids


def _presence(refs: GraspGroup, contacts_obj: np.ndarray, obj_cam: np.ndarray, ids: np.ndarray, r, renderer: Renderer) -> np.ndarray:
    """Presence (M,) of targets in the frame just rendered (``renderer``'s last scene, noise-free)."""
    if len(refs) == 0:
        return np.zeros(0, bool)
    from .references import contacts_in_camera

    poses = {int(o): obj_cam[k] for k, o in enumerate(ids)}
    cam = contacts_in_camera(contacts_obj, refs.object_ids, poses)
    hits = renderer.first_hits(cam.reshape(-1, 3)).reshape(-1, 2)
    return presence(cam, hits, renderer.K, (renderer.width, renderer.height))


def _references(cfg, scene: Scene, ids, obj_cam0, cam0, points_q, render0, renderer, annotate_fn, rng):
    """Choose the references in frame 0; None when the scene does not give enough."""
    from tracking_zoo.objects.scene_labels import SceneObject, scene_grasps

    objs = [SceneObject(int(o), m, annotate_fn(m), obj_cam0[k]) for k, (o, m) in enumerate(zip(ids, scene.models))]
    cloud = points_q.astype(np.float64) * storage.POINT_SCALE
    cands = scene_grasps(objs, cam0, cloud=cloud, max_mu=float(cfg.reference_max_mu))
    if len(cands) < cfg.num_references:
        return None
    contacts_obj = np.zeros((len(cands), 2, 3))
    for k, o in enumerate(ids):
        sel = np.nonzero(cands.object_ids == o)[0]
        if sel.size:
            local = cands[sel].transform(invert_pose(obj_cam0[k]))
            contacts_obj[sel] = contacts_in_object_frame(local, scene.models[k].mesh)
    present = _presence(cands, contacts_obj, obj_cam0, ids, render0, renderer)
    moving_ids = {int(o) for o, mov in zip(ids, scene.moving) if mov}
    pick = choose_references(cands, present, moving_ids, rng, int(cfg.num_references), float(cfg.min_moving_share))
    if len(pick) < cfg.num_references:
        return None
    refs = cands[pick]
    on_moving = np.isin(refs.object_ids, list(moving_ids)).mean()
    if on_moving + 1e-9 < cfg.min_moving_share:
        return None
    return refs.with_columns(track_ids=np.arange(len(refs), dtype=np.int64)), contacts_obj[pick]


def folder_for(cfg, split: str, mesh_hashes: dict[str, str]) -> Path:
    """Where a split's data lives: data_root()/moving_synth/<split>-<config-hash>/."""
    from tracking_zoo.paths import data_root

    return data_root() / "moving_synth" / f"{split}-{split_hash(cfg, split, mesh_hashes)}"


def prepare_split(cfg, split: str, progress: bool = True) -> Path:
    """Return the split's folder, generating it first (into a temp folder, renamed when complete)."""
    from tracking_zoo.objects.library import mesh_hash
    from tracking_zoo.progress import track

    from .objects_io import annotation_settings, models_by_name

    sc = split_config(cfg, split)
    models = list(models_by_name(sc["objects"]).values())
    hashes = {m.name: mesh_hash(m) for m in models}
    final = folder_for(cfg, split, hashes)
    if (final / storage.MANIFEST).is_file():
        storage.read_manifest(final)
        return final
    if final.exists():
        raise DataError(
            f"{final}: exists but has no {storage.MANIFEST} (incomplete); delete it to regenerate the split"
        )
    from tracking_zoo.objects.annotation import annotate

    settings = annotation_settings(cfg)
    cache: dict[str, object] = {}

    def annotate_fn(model):
        if model.name not in cache:
            cache[model.name] = annotate(model, settings)
        return cache[model.name]

    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{final.name}-", dir=final.parent))
    try:
        entries = []
        used: dict[str, object] = {}
        items = range(int(sc["sequences"]))
        iterator = track(items, f"moving_synth {split}", total=len(items)) if progress else items
        for i in iterator:
            arrays, entry = generate_sequence(cfg, split, i, models, annotate_fn)
            entry["file"] = f"seq_{i:04d}.npz"
            entry["sha256"] = storage.write_npz(tmp / entry["file"], arrays)
            entries.append(entry)
            for name in entry["object_names"]:
                used[name] = next(m for m in models if m.name == name)
        mesh_arrays = {}
        for name, m in sorted(used.items()):
            mesh_arrays[f"{name}.vertices"] = np.asarray(m.mesh.vertices, np.float64)
            mesh_arrays[f"{name}.faces"] = np.asarray(m.mesh.faces, np.int64)
        objects_sha = storage.write_npz(tmp / "objects.npz", mesh_arrays)
        manifest = {
            "format_version": storage.FORMAT_VERSION,
            "dataset": "moving_synth",
            "split": split,
            "config_hash": final.name.rsplit("-", 1)[1],
            "object_set": sc["objects"],
            "config": {k: v for k, v in cfg_dict(cfg).items() if k != "splits"} | {"split": sc},
            "objects": {
                name: {"family": m.family, "mesh_hash": hashes[name], "symmetry": m.symmetry.to_dict()}
                for name, m in sorted(used.items())
            },
            "objects_sha256": objects_sha,
            "sequences": entries,
        }
        (tmp / storage.MANIFEST).write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
        try:
            os.rename(tmp, final)
        except OSError:
            if (final / storage.MANIFEST).is_file():  # another process finished the same split first
                shutil.rmtree(tmp, ignore_errors=True)
            else:
                raise
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return final
