"""The antipodal detector's computation (imported lazily by :class:`tz_antipodal.AntipodalDetector`)."""

from __future__ import annotations

import numpy as np

from tracking_zoo.conventions import FINGER_LENGTH, FINGER_WIDTH, GRIPPER_HEIGHT, MAX_GRASP_WIDTH
from tracking_zoo.errors import ConfigError, InputError
from tracking_zoo.grasps import GraspGroup
from tracking_zoo.objects.contacts import APPROACH_DIST, WIDTH_MARGIN, boxes_below_plane
from tracking_zoo.threads import set_open3d_threads, single_blas_thread

#: Partners kept per seed (the most antipodal ones); the second, wider search when too few grasps.
PARTNERS = 4
WIDE_PARTNERS = 16
#: Points used to find the table plane, and its inlier distance (m).
TABLE_SAMPLES = 3000
TABLE_DIST = 0.004
#: Observed points between the fingers at which the support factor saturates.
FULL_SUPPORT = 10
#: Grasps checked for collision per batch (bounds the (points x grasps) arrays).
BATCH = 1024
#: Relative tolerance of the round-section test (equal contact distances to a common centre).
ROUND_TOL = 0.2
#: Smallest sideways share of a normal (sine of its angle to the line of sight) for the side-on test.
MIN_SIDE = 0.3


def check_config(cfg) -> None:
    """Raise ConfigError for values the detector cannot work with."""
    if cfg.num_grasps < 1:
        raise ConfigError(f"detector.num_grasps must be >= 1, got {cfg.num_grasps}")
    if not 0.001 <= cfg.voxel_size <= 0.02:
        raise ConfigError(f"detector.voxel_size must be in [0.001, 0.02] m, got {cfg.voxel_size}")
    if not 0.0 < cfg.depth <= FINGER_LENGTH:
        raise ConfigError(f"detector.depth must be in (0, {FINGER_LENGTH}] m, got {cfg.depth}")
    if cfg.num_seeds < 1:
        raise ConfigError(f"detector.num_seeds must be >= 1, got {cfg.num_seeds}")
    if cfg.threads < 0:
        raise ConfigError(f"detector.threads must be >= 0 (0 = open3d's default), got {cfg.threads}")


def _validate(points) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise InputError(f"antipodal detector: points must have shape (N, 3), got {pts.shape}")
    if len(pts) == 0:
        raise InputError("antipodal detector: the point cloud is empty")
    if not np.all(np.isfinite(pts)):
        raise InputError("antipodal detector: the point cloud contains NaN or inf")
    return pts


def _table_plane(pts: np.ndarray, cfg) -> np.ndarray | None:
    """The dominant plane (a, b, c, d) with the camera (origin) on its positive side, or None
    when it holds less than ``cfg.table_min_share`` of the points. RANSAC on a random subset."""
    import open3d as o3d

    if len(pts) < 50:
        return None
    rng = np.random.default_rng(cfg.seed)
    sub = pts[rng.choice(len(pts), size=min(len(pts), TABLE_SAMPLES), replace=False)]
    set_open3d_threads(cfg.threads)
    o3d.utility.random.seed(cfg.seed)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(sub))
    model, inliers = pcd.segment_plane(distance_threshold=TABLE_DIST, ransac_n=3, num_iterations=100)
    if len(inliers) < cfg.table_min_share * len(sub):
        return None
    plane = np.asarray(model, dtype=np.float64)
    plane /= np.linalg.norm(plane[:3])
    return -plane if plane[3] < 0 else plane


def _cloud_with_normals(pts: np.ndarray, cfg) -> tuple[np.ndarray, np.ndarray]:
    """Voxel-downsampled points (n, 3) and outward normals (n, 3), oriented towards the camera."""
    import open3d as o3d

    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts)).voxel_down_sample(cfg.voxel_size)
    n = len(pcd.points)
    if n < 3:
        return np.asarray(pcd.points), np.zeros((n, 3))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=cfg.normal_radius, max_nn=30))
    pcd.orient_normals_towards_camera_location(np.zeros(3))
    return np.asarray(pcd.points), np.asarray(pcd.normals)


def _pairs(P: np.ndarray, N: np.ndarray, seeds: np.ndarray, cfg, partners: int = 4, side_normals: bool = False):
    """Antipodal pairs (seed idx, partner idx, mu): every seed against every point, keeping each
    seed's ``partners`` best partners with mu <= max_mu and a contact distance that fits the gripper.

    Outward normals of a pair must face away from each other along the line joining them; mu is
    the tangent of the larger of the two angles (the two-contact antipodal test). With
    ``side_normals`` a pair also passes on its side-on normals (line-of-sight part removed, both
    at least MIN_SIDE long), and mu is the smaller of the two tests'.
    """
    cos_max = np.cos(np.arctan(cfg.max_mu))
    out_s, out_j, out_mu = [], [], []
    P32, N32 = P.astype(np.float32), N.astype(np.float32)
    sq = np.einsum("ij,ij->i", P32, P32)
    np_ = np.einsum("ij,ij->i", N32, P32)  # n_j . p_j
    Q = None
    if side_normals:
        # A partial view sees the upper part of a round section, whose normals lean towards the
        # camera; the unseen contacts at its widest part face sideways. Their side-on normals:
        # the seen normals without their component along the line of sight (camera at the origin).
        v = P32 / np.maximum(np.linalg.norm(P32, axis=1, keepdims=True), 1e-9)
        Q = N32 - np.einsum("ij,ij->i", N32, v)[:, None] * v
        qn = np.linalg.norm(Q, axis=1)
        Q32 = (Q / np.maximum(qn, 1e-9)[:, None]).astype(np.float32)
        qp = np.einsum("ij,ij->i", Q32, P32)
    lo2, hi2 = (2 * cfg.voxel_size) ** 2, (MAX_GRASP_WIDTH - WIDTH_MARGIN) ** 2
    for s in range(0, len(seeds), 512):
        sd = seeds[s : s + 512]
        # All seed-partner terms from matrix products: |p_j - p_s|^2, n_s . (p_j - p_s), n_j . (p_j - p_s).
        d2 = sq[sd][:, None] + sq[None, :] - 2 * (P32[sd] @ P32.T)
        a1 = N32[sd] @ P32.T - np_[sd][:, None]
        a2 = np_[None, :] - P32[sd] @ N32.T
        dist = np.sqrt(np.maximum(d2, 1e-12))
        cmin = np.minimum(-a1, a2) / dist  # cos of the larger angle to the joining line
        if Q is not None:
            # The same test with the normals' components along the line of sight removed.
            b1 = Q32[sd] @ P32.T - qp[sd][:, None]
            b2 = qp[None, :] - P32[sd] @ Q32.T
            seen = (qn[sd][:, None] >= MIN_SIDE) & (qn[None, :] >= MIN_SIDE)
            cmin = np.where(seen, np.maximum(cmin, np.minimum(-b1, b2) / dist), cmin)
        ok = (cmin >= cos_max) & (d2 > lo2) & (d2 <= hi2)
        cmin = np.where(ok, cmin, -1.0)
        k = min(partners, cmin.shape[1])
        best = np.argpartition(-cmin, k - 1, axis=1)[:, :k]  # (b, k) largest cos = smallest mu
        c_best = np.take_along_axis(cmin, best, 1)
        valid = c_best > 0
        b_idx = np.repeat(np.arange(len(sd))[:, None], k, 1)[valid]
        out_s.append(sd[b_idx])
        out_j.append(best[valid])
        c = np.clip(c_best[valid], 1e-6, 1.0)
        out_mu.append(np.sqrt(1 - c**2) / c)
    s_idx, j_idx, mu = np.concatenate(out_s), np.concatenate(out_j), np.concatenate(out_mu).astype(np.float64)
    # a pair found from both ends counts once
    lo, hi = np.minimum(s_idx, j_idx), np.maximum(s_idx, j_idx)
    _, uniq = np.unique(lo.astype(np.int64) * len(P) + hi, return_index=True)
    return s_idx[uniq], j_idx[uniq], mu[uniq]


def _grasp_frames(P: np.ndarray, s_idx, j_idx, tilts_deg, depth: float, N: np.ndarray | None = None):
    """Rotations (G, 3, 3), translations (G, 3), widths (G,) and pair index (G,) for every pair x tilt."""
    a, b = P[s_idx], P[j_idx]
    u = b - a
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    y = u
    if N is not None:
        # Close along the bisector of the two inward normals: the normals of a partial view lean
        # towards the camera by about the same angle on both sides, and the bisector cancels that.
        bis = N[j_idx] - N[s_idx]
        nb = np.linalg.norm(bis, axis=1, keepdims=True)
        y = np.where(nb > 1.0, bis / np.maximum(nb, 1e-9), u)
    width = np.abs(np.einsum("ij,ij->i", b - a, y))
    c = (a + b) / 2
    if N is not None:
        # On a curved surface the seen contacts lie in front of the widest section: move the closing
        # line to where the two inward normal lines pass closest (the local centre of curvature),
        # and open it to the section seen from there.
        na, nb_ = -N[s_idx], -N[j_idx]
        w0 = a - b
        aa, bb, cc = np.einsum("ij,ij->i", na, na), np.einsum("ij,ij->i", na, nb_), np.einsum("ij,ij->i", nb_, nb_)
        dd, ee = np.einsum("ij,ij->i", na, w0), np.einsum("ij,ij->i", nb_, w0)
        den = aa * cc - bb**2
        curved = den > 0.05  # normals at least ~13 deg apart from parallel
        sa = np.where(curved, (bb * ee - cc * dd) / np.where(curved, den, 1.0), 0.0)
        sb = np.where(curved, (aa * ee - bb * dd) / np.where(curved, den, 1.0), 0.0)
        centre = ((a + sa[:, None] * na) + (b + sb[:, None] * nb_)) / 2
        ra, rb = np.linalg.norm(a - centre, axis=1), np.linalg.norm(b - centre, axis=1)
        radius = np.maximum(ra, rb)
        gap = np.linalg.norm((a + sa[:, None] * na) - (b + sb[:, None] * nb_), axis=1)
        # a round section: both contacts about equally far from a well-defined centre
        round_ = (np.abs(ra - rb) < ROUND_TOL * radius) & (gap < ROUND_TOL * radius)
        ok = curved & round_ & (sa > 0) & (sb > 0) & (2 * radius + WIDTH_MARGIN <= MAX_GRASP_WIDTH)
        c = np.where(ok[:, None], centre, c)
        width = np.where(ok, 2 * radius, width)
    view = c / np.maximum(np.linalg.norm(c, axis=1, keepdims=True), 1e-9)  # camera at the origin
    x0 = view - np.einsum("ij,ij->i", view, y)[:, None] * y
    norm = np.linalg.norm(x0, axis=1)
    good = norm > 0.2  # closing axis not too close to the viewing ray
    x0 = x0 / np.maximum(norm, 1e-9)[:, None]
    z0 = np.cross(x0, y)
    Rs, ts, ws, pair = [], [], [], []
    for tilt in np.deg2rad(np.asarray(tilts_deg, dtype=np.float64)):
        x = np.cos(tilt) * x0 + np.sin(tilt) * z0  # a turn about the closing axis
        z = np.cross(x, y)
        R = np.stack([x, y, z], axis=-1)
        Rs.append(R[good])
        ts.append((c - (depth / 2) * x)[good])
        ws.append(width[good] + WIDTH_MARGIN)
        pair.append(np.nonzero(good)[0])
    return np.concatenate(Rs), np.concatenate(ts), np.concatenate(ws), np.concatenate(pair)


def _rank_within(groups: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(G,) rank of each value inside its group (0 = smallest), for group labels (G,) and values (G,)."""
    order = np.lexsort((values, groups))
    g = groups[order]
    start = np.r_[0, np.nonzero(g[1:] != g[:-1])[0] + 1]
    first = np.repeat(start, np.diff(np.r_[start, len(g)]))
    rank = np.empty(len(g), np.int64)
    rank[order] = np.arange(len(g)) - first
    return rank


def _body_and_support(P: np.ndarray, R: np.ndarray, t: np.ndarray, w: np.ndarray, depth: float):
    """(G,) bool collision with points P (n, 3) and (G,) int support counts, dense per batch."""
    G = len(t)
    coll = np.zeros(G, bool)
    support = np.zeros(G, np.int64)
    P32 = P.astype(np.float32)
    for s in range(0, G, BATCH):
        Rb = R[s : s + BATCH].astype(np.float32)
        tb = t[s : s + BATCH].astype(np.float32)
        off = np.einsum("gj,gjc->gc", tb, Rb)  # t in each grasp's axes
        X = P32 @ Rb[:, :, 0].T - off[:, 0]
        Y = np.abs(P32 @ Rb[:, :, 1].T - off[:, 1])
        slab = np.abs(P32 @ Rb[:, :, 2].T - off[:, 2]) < GRIPPER_HEIGHT / 2
        half = (w[s : s + BATCH] / 2).astype(np.float32)
        back = depth - FINGER_LENGTH
        x_in = (X > back - FINGER_WIDTH - APPROACH_DIST) & (X < depth)
        near = slab & x_in & (Y < half + FINGER_WIDTH)
        closing = (X > back) & (Y <= half)
        coll[s : s + BATCH] = (near & ~closing).any(0)
        support[s : s + BATCH] = (near & closing).sum(0)
    return coll, support


def detect_points(points, cfg) -> GraspGroup:
    """Grasps (camera frame) for a cloud (N, 3): at most ``cfg.num_grasps``, sorted by score."""
    pts = _validate(points)
    with single_blas_thread():
        return _detect(pts, cfg)


def _detect(pts: np.ndarray, cfg) -> GraspGroup:
    plane = _table_plane(pts, cfg)
    if plane is not None:
        pts = pts[pts @ plane[:3] + plane[3] > TABLE_DIST + 0.001]  # the objects: above the table
    if len(pts) < 3:
        return GraspGroup.empty()
    P, N = _cloud_with_normals(pts, cfg)
    if len(P) < 3:
        return GraspGroup.empty()
    rng = np.random.default_rng(cfg.seed)
    seeds = np.sort(rng.choice(len(P), size=min(cfg.num_seeds, len(P)), replace=False))
    found = _search(P, N, plane, seeds, PARTNERS, cfg)
    if len(found) < cfg.num_grasps and (len(seeds) < len(P) or PARTNERS < len(P)):
        # Too few valid grasps: search again with every point as a seed and more partners each.
        found = _search(P, N, plane, np.arange(len(P)), WIDE_PARTNERS, cfg)
    return found


def _search(P: np.ndarray, N: np.ndarray, plane, seeds: np.ndarray, partners: int, cfg) -> GraspGroup:
    """Pairs -> grasps -> collision filter (best pairs first, until M are kept) -> the best M by score."""
    s_idx, j_idx, mu = _pairs(P, N, seeds, cfg, partners, bool(cfg.side_normals))
    if s_idx.size == 0:
        return GraspGroup.empty()
    R, t, w, pair = _grasp_frames(P, s_idx, j_idx, cfg.tilts_deg, cfg.depth, N)
    if len(t) == 0:
        return GraspGroup.empty()
    # Spread over the surface: every seed's best candidate comes before any seed's second best
    # (ranked by mu inside each rank), so a few very antipodal regions cannot fill all M slots.
    rank = _rank_within(s_idx[pair], mu[pair])
    order = np.lexsort((mu[pair], rank))  # check only as many as needed, in this order
    R, t, w, pair = R[order], t[order], w[order], pair[order]
    kept: list[np.ndarray] = []
    supports: list[np.ndarray] = []
    n_kept = 0
    for s in range(0, len(t), BATCH):
        sl = slice(s, s + BATCH)
        coll, support = _body_and_support(P, R[sl], t[sl], w[sl], cfg.depth)
        if plane is not None:
            coll |= boxes_below_plane(R[sl], t[sl], w[sl], cfg.depth, plane)  # through the table
        ok = ~coll
        kept.append(np.arange(s, min(s + BATCH, len(t)))[ok])
        supports.append(support[ok])
        n_kept += int(ok.sum())
        if n_kept >= cfg.num_grasps:  # enough: the best pairs come first
            break
    idx = np.concatenate(kept)
    if idx.size == 0:
        return GraspGroup.empty()
    support = np.concatenate(supports)
    score = (1.1 - mu[pair[idx]]) * np.minimum(1.0, support / FULL_SUPPORT)
    best = np.argsort(-score, kind="stable")[: cfg.num_grasps]
    idx = idx[best]
    return GraspGroup.from_parts(
        R[idx], t[idx], scores=score[best], widths=w[idx], heights=GRIPPER_HEIGHT, depths=cfg.depth
    )
