"""One frame's public detections from its ground truth (imported lazily by :class:`tz_oracle.OracleDetector`).

Per object of the frame: its labels (:mod:`.labels`) moved by the object's pose; those with a
contact within ``visible_dist`` of an observed point of the object (visible), whose gripper stays
above the table and clear of the other objects; ``per_object`` of them drawn at random. Then a
random ``1 - recall`` share dropped, false positives added, every grasp moved by the pose noise,
and at most ``num_grasps`` kept, best score first. Each stage draws from its own random stream,
seeded by the frame, so that changing one option leaves the other stages' draws as they were.
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from tracking_zoo.frames import Frame, FrameTruth, ObjectInfo
from tracking_zoo.grasps import DEPTH, HEIGHT, OBJECT_ID, ROT, SCORE, TRANS, WIDTH, GraspGroup
from tracking_zoo.objects.contacts import boxes_below_plane, points_collide

from .labels import ObjectLabels, object_labels
from .settings import OracleConfig

TABLE_PLANE = np.array([0.0, 0.0, 1.0, 0.0])  # world z = 0
#: Width and depth ranges of false positives placed on the table (m).
TABLE_WIDTHS = (0.02, 0.08)
TABLE_DEPTHS = (0.01, 0.04)
#: Labels tested at a time (at least), per object.
BATCH = 1024
STAGES = ("draw", "recall", "false_positives", "noise", "subset")


def frame_streams(seed: int, frame: Frame, truth: FrameTruth) -> dict[str, np.random.Generator]:
    """One generator per stage, seeded by ``seed``, the frame index and the frame's object poses."""
    poses = zlib.crc32(np.ascontiguousarray(truth.object_poses).tobytes())
    children = np.random.SeedSequence([seed, frame.index, poses]).spawn(len(STAGES))
    return {name: np.random.default_rng(s) for name, s in zip(STAGES, children)}


def _posed(labels: ObjectLabels, idx: np.ndarray, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Label rows ``idx`` (n, 17) and their contacts (n, 2, 3) moved into the camera frame by ``pose`` (4, 4)."""
    rows = labels.grasps[idx].copy()
    R = pose[:3, :3]
    rows[:, ROT] = np.einsum("ij,njk->nik", R, rows[:, ROT].reshape(-1, 3, 3)).reshape(-1, 9)
    rows[:, TRANS] = rows[:, TRANS] @ R.T + pose[:3, 3]
    return rows, labels.contacts[idx] @ R.T + pose[:3, 3]


def visible_mask(contacts: np.ndarray, observed: np.ndarray, dist: float) -> np.ndarray:
    """(n,) bool: at least one of a grasp's two contacts (n, 2, 3) lies within ``dist`` of an observed
    point (m, 3); ``dist`` = 0 keeps every grasp."""
    if dist <= 0:
        return np.ones(len(contacts), bool)
    if len(observed) == 0 or len(contacts) == 0:
        return np.zeros(len(contacts), bool)
    d, _ = cKDTree(observed).query(contacts.reshape(-1, 3), distance_upper_bound=dist)
    return np.isfinite(d).reshape(-1, 2).any(axis=1)


def _above_table(rows: np.ndarray, camera_pose: np.ndarray) -> np.ndarray:
    Rw = np.einsum("ij,njk->nik", camera_pose[:3, :3], rows[:, ROT].reshape(-1, 3, 3))
    tw = rows[:, TRANS] @ camera_pose[:3, :3].T + camera_pose[:3, 3]
    return ~boxes_below_plane(Rw, tw, rows[:, WIDTH], rows[:, DEPTH], TABLE_PLANE)


def true_grasps(frame: Frame, truth: FrameTruth, objects: Mapping[int, ObjectInfo], cfg: OracleConfig,
                rng: np.random.Generator) -> np.ndarray:
    """(n, 17) the drawn labels of every object of the frame, camera frame, object ids set.

    Per object the labels are taken in a random order and tested batch by batch (visible, above the
    table, clear of the other objects) until ``per_object`` pass: a uniform draw among the labels
    that pass, without testing all of them (0: test all, keep all)."""
    ids = [int(o) for o in truth.object_ids]
    labels = {o: object_labels(objects[o], cfg.annotation_points, cfg.annotation_views, cfg.max_mu) for o in ids}
    surfaces = {o: labels[o].surface @ truth.object_poses[k][:3, :3].T + truth.object_poses[k][:3, 3]
                for k, o in enumerate(ids)}
    out = []
    for k, oid in enumerate(ids):
        order = rng.permutation(len(labels[oid].grasps))
        observed = frame.points[truth.point_object_ids == oid]
        others = [s for o, s in surfaces.items() if o != oid]
        others_pts = np.concatenate(others) if others else np.zeros((0, 3))
        want = cfg.per_object if cfg.per_object > 0 else len(order)
        start = 0
        while want > 0 and start < len(order):
            batch = order[start:start + max(4 * want, BATCH)]
            start += len(batch)
            rows, contacts = _posed(labels[oid], batch, truth.object_poses[k])
            keep = visible_mask(contacts, observed, cfg.visible_dist)
            keep[keep] = _above_table(rows[keep], frame.camera_pose)
            rows = rows[keep]
            if len(others_pts) and len(rows):
                rows = rows[~points_collide(others_pts, rows[:, TRANS], rows[:, ROT].reshape(-1, 3, 3),
                                            rows[:, WIDTH], rows[:, DEPTH], rows[:, HEIGHT])]
            rows = rows[:want]
            rows[:, OBJECT_ID] = oid
            out.append(rows)
            want -= len(rows)
    return np.concatenate(out) if out else np.zeros((0, 17))


def false_grasps(n: int, frame: Frame, truth: FrameTruth, objects: Mapping[int, ObjectInfo], cfg: OracleConfig,
                 scores: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(n, 17) false positives: a ``table_share`` on observed table points (approaching from the
    camera, a random opening and turn), the rest another object's labels laid on an object of the
    frame at a random turn about it. Scores are drawn from ``scores`` (the true grasps'), so that
    the score alone does not tell them apart. Object id -1."""
    if n == 0:
        return np.zeros((0, 17))
    ids = [int(o) for o in truth.object_ids]
    table = frame.points[truth.point_object_ids == 0]
    n_table = int(rng.binomial(n, cfg.table_share)) if len(table) else 0
    if not ids:
        n_table = n if len(table) else 0
    rows = np.zeros((n, 17))
    # on the table
    if n_table:
        t = table[rng.integers(0, len(table), n_table)].astype(np.float64)
        approach = t / np.linalg.norm(t, axis=1, keepdims=True)
        helper = np.where(np.abs(approach[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
        y = np.cross(approach, helper)
        y /= np.linalg.norm(y, axis=1, keepdims=True)
        R = np.stack([approach, y, np.cross(approach, y)], axis=2)
        turn = Rotation.from_rotvec(rng.uniform(0, np.pi, n_table)[:, None] * np.array([[1.0, 0, 0]])).as_matrix()
        rows[:n_table, ROT] = (R @ turn).reshape(-1, 9)
        rows[:n_table, TRANS] = t
        rows[:n_table, WIDTH] = rng.uniform(*TABLE_WIDTHS, n_table)
        rows[:n_table, DEPTH] = rng.uniform(*TABLE_DEPTHS, n_table)
        rows[:n_table, HEIGHT] = 0.02
    # other objects' labels on the frame's objects
    m = n - n_table
    if m:
        host = rng.integers(0, len(ids), m)
        for h in np.unique(host):
            sel = np.nonzero(host == h)[0]
            donors = [o for o in ids if o != ids[h]] or [ids[h]]
            donor = object_labels(objects[donors[rng.integers(0, len(donors))]], cfg.annotation_points,
                                  cfg.annotation_views, cfg.max_mu)
            if len(donor.grasps) == 0:
                continue
            g = donor.grasps[rng.integers(0, len(donor.grasps), len(sel))].copy()
            turn = Rotation.random(len(sel), random_state=rng).as_matrix()  # about the object's origin
            T = truth.object_poses[h]
            R = np.einsum("ij,njk,nkl->nil", T[:3, :3], turn, g[:, ROT].reshape(-1, 3, 3))
            t = np.einsum("ij,njk,nk->ni", T[:3, :3], turn, g[:, TRANS]) + T[:3, 3]
            g[:, ROT] = R.reshape(-1, 9)
            g[:, TRANS] = t
            rows[sel + n_table] = g
    ok = rows[:, ROT].any(axis=1)  # rows never filled (a donor without labels) are dropped
    rows = rows[ok]
    rows[:, SCORE] = rng.choice(scores, len(rows)) if len(scores) else 1.0
    rows[:, OBJECT_ID] = -1
    return rows


def add_noise(rows: np.ndarray, noise_t: float, noise_deg: float, rng: np.random.Generator) -> np.ndarray:
    """Rows (n, 17) moved by an isotropic Gaussian offset of RMS length ``noise_t`` (m) and turned
    (about the grasp's own centre) by an isotropic Gaussian rotation vector of RMS angle ``noise_deg``."""
    out = rows.copy()
    n = len(out)
    if n == 0:
        return out
    out[:, TRANS] += rng.normal(0.0, noise_t / np.sqrt(3.0), (n, 3))
    turn = Rotation.from_rotvec(rng.normal(0.0, np.deg2rad(noise_deg) / np.sqrt(3.0), (n, 3))).as_matrix()
    out[:, ROT] = np.einsum("nij,njk->nik", out[:, ROT].reshape(-1, 3, 3), turn).reshape(-1, 9)
    return out


def detect_from_truth(frame: Frame, truth: FrameTruth, objects: Mapping[int, ObjectInfo], cfg: OracleConfig) -> GraspGroup:
    """The frame's public detections (camera frame, best first, object id -1) under ``cfg`` (resolved)."""
    rng = frame_streams(cfg.seed, frame, truth)
    rows = true_grasps(frame, truth, objects, cfg, rng["draw"])
    rows = rows[rng["recall"].random(len(rows)) < cfg.recall]
    fp = cfg.false_positives
    n_false = int(round(fp * len(rows) / (1.0 - fp))) if len(rows) else 0
    fake = false_grasps(n_false, frame, truth, objects, cfg, rows[:, SCORE], rng["false_positives"])
    rows[:, OBJECT_ID] = -1  # detections name no object: trackers must not learn identity from them
    rows = add_noise(np.concatenate([rows, fake]), cfg.noise_t, cfg.noise_deg, rng["noise"])
    if len(rows) > cfg.num_grasps:
        rows = rows[rng["subset"].choice(len(rows), cfg.num_grasps, replace=False)]
    rows = rows[np.argsort(-rows[:, SCORE], kind="stable")]
    return GraspGroup(rows)
