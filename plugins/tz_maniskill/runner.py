"""Runs the executor's episodes: builds the simulator once, swaps scenes, collects the records."""

from __future__ import annotations

import logging
import os
import time
import warnings
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from tracking_zoo import progress

from .scenes import scene_list, tray_offsets


def make_env(cfg: Any, scene_objects: list[dict], render: bool = True) -> Any:
    """``gym.make`` of the task on the CPU simulator and renderer, with the wrist camera of ``cfg``
    (``render=False``: physics only, state observations, no renderer to start)."""
    os.environ.setdefault("MS_SKIP_ASSET_DOWNLOAD_PROMPT", "1")
    warnings.filterwarnings("ignore", module="mani_skill")
    logging.getLogger("mani_skill").setLevel(logging.ERROR)
    import gymnasium as gym

    from . import env as _env  # noqa: F401  (registers the task)

    return gym.make(
        _env.ENV_ID,
        obs_mode="pointcloud" if render else "state",
        sim_backend="physx_cpu",
        render_backend="cpu" if render else "none",
        control_mode="pd_ee_pose",
        scene_objects=scene_objects,
        motion_mode=cfg.motion,
        tray_friction=cfg.tray_friction,
        sensor_configs=dict(hand_camera=dict(width=cfg.camera_width, height=cfg.camera_height,
                                             fov=float(np.deg2rad(cfg.camera_fov_deg)), near=0.01, far=2.0)),
    )


def episode_seed(seed: int, scene: str, episode: int) -> int:
    """A stable per-episode seed from the run seed, the scene name and the episode number."""
    return zlib.crc32(f"{seed}/{scene}/{episode}".encode()) & 0x7FFFFFFF


def run_episodes(cfg: Any, detector: Any, tracker: Any, run_dir: Path, seed: int) -> list[dict]:
    """All episodes of the run; per-episode recordings under ``run_dir/recordings/``."""
    from . import assets
    from .loop import Episode
    from .motion import crossing_layout, sample_motion
    from .pictures import EpisodeStrip
    from .recording import EpisodeRecorder

    models = assets.load_models(cfg.objects)
    scenes = scene_list(models, cfg.scenes, cfg.num_single, cfg.num_multi, cfg.objects_per_multi_scene)
    jobs = [(s, e) for s in scenes for e in range(cfg.episodes)]
    if cfg.episode_limit > 0:
        jobs = jobs[: cfg.episode_limit]
    used = sorted({i for s, _ in jobs for i in s.objects})
    sim_objects = {i: assets.prepare(models[i], cfg.coacd_threshold) for i in progress.track(used, "convex decomposition")}
    env = None
    warmup: dict = {}  # the run's first detect and track are untimed warm-up calls
    rows: list[dict] = []
    current = None
    for n, (scene, e) in enumerate(progress.track(jobs, "episodes")):
        specs = []
        for k, i in enumerate(scene.objects):
            d = dict(sim_objects[i].__dict__)
            d["name"] = f"{d['name']}#{k}"
            specs.append(d)
        setup_s = 0.0
        if env is None:
            t0 = time.perf_counter()
            env = make_env(cfg, specs)
            setup_s = time.perf_counter() - t0  # simulator and renderer start, once per run
        t_wall = time.perf_counter()
        reconfigure = current != scene.name
        env.unwrapped.scene_objects = specs
        current = scene.name
        s = episode_seed(seed, scene.name, e)
        rng = np.random.default_rng(s)
        options = dict(reconfigure=reconfigure)
        tray_speed = cfg.max_speed_mps
        if scene.kind == "multi" and cfg.crossing_speed_mps > 0:
            # Look-alikes pass each other on the tray; the tray's own motion gets the rest of the speed limit.
            offsets, crossing = crossing_layout(rng, np.array([o["radius_xy"] for o in specs]), cfg.crossing_speed_mps)
            reach = np.linalg.norm(offsets[:, :2], axis=1) + np.asarray(crossing.amp)
            options["crossing"] = crossing.to_dict()
            tray_speed = max(0.0, cfg.max_speed_mps - crossing.peak_speed())
        else:
            offsets = tray_offsets(len(specs), rng)
            reach = np.linalg.norm(offsets[:, :2], axis=1)
        max_offset = float(np.max(reach) + max(o["half_extent_xy"] for o in specs))
        motion = sample_motion(rng, tuple(cfg.workspace_centre), tray_speed, np.deg2rad(cfg.max_yaw_rate_dps), max_offset)
        env.reset(seed=s, options=dict(options, motion=motion.to_dict(), offsets=offsets.tolist()))
        rec_path = run_dir / "recordings" / f"episode_{n:03d}.rrd" if cfg.record else None
        recorder = EpisodeRecorder(rec_path, f"episode_{n:03d}", cfg.record_image_every)
        names = [models[i].name for i in scene.objects]
        strip = EpisodeStrip() if cfg.pictures else None
        stats = Episode(env.unwrapped, cfg, detector, tracker, names, rng, recorder, strip, warmup).run()
        row = {"episode": n, "scene": scene.name, "kind": scene.kind, "scene_episode": e, "seed": s}
        row.update(stats.row())
        if row["object"] in ("", "none") and scene.kind == "single":
            row["object"] = names[0]
        row["wall_s"] = time.perf_counter() - t_wall
        picture = run_dir / "episodes" / f"{n}.png"
        if strip is not None:
            strip.save(picture, f"episode {n} {scene.name} #{e}: {row['reason']} (tracker {tracker.name}, {cfg.motion}, {cfg.tick_mode} tick)")
        row["setup_s"] = setup_s
        row["tick_mode"] = cfg.tick_mode
        row["motion"] = cfg.motion
        row["max_speed_mps"] = cfg.max_speed_mps
        row["recording"] = str(rec_path.relative_to(run_dir)) if rec_path else ""
        row["picture"] = str(picture.relative_to(run_dir)) if strip is not None else ""
        rows.append(row)
        progress.status(f"episode {n} {scene.name}: {row['reason']} ({row['wall_s']:.1f} s)")
    if env is not None:
        env.close()
    return rows
