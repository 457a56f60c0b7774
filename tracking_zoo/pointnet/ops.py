"""Point operators of PointNet++ in plain torch, with graspnet-baseline's semantics.

graspnet-baseline's ``pointnet2`` extension only has CUDA kernels; these are
written from the kernels' documented behaviour so that a network trained with
them behaves the same way (see ``official-code-notes.md`` section 2.6):

* farthest point sampling starts at index 0 and never picks points with
  ``|p|^2 <= 1e-3`` (the kernel skips them);
* ball and cylinder queries return the *first* ``nsample`` in-range indices in
  point order (not the nearest), pad missing slots with the first hit, and give
  index 0 for an empty query;
* three-NN returns Euclidean distances (the kernel's squared ones, square-rooted).

Index work (sampling, queries) runs without gradients; grouping, gathering and
interpolation are plain indexing and keep autograd. Every op works on CPU and
GPU tensors alike. On GPU, queries are processed in chunks of query rows so
the dense (chunk, N) masks stay near :data:`CHUNK_ELEMS` elements; on CPU the
queries use a scipy KD-tree (a dense mask over 20000 points costs ~50x more on
two cores) and give the same indices.
"""

from __future__ import annotations

import itertools

import numpy as np
import torch

CHUNK_ELEMS = 1 << 22  # elements of one dense (queries x points) block
POINT_BLOCK = 2048  # points per k-d tree block of :func:`first_ball_pairs` (point order)
_FPS_SKIP_SQNORM = 1e-3  # the CUDA kernel ignores points this close to the origin
_EXACT = "donot_use_mm_for_euclid_dist"  # the matmul form loses ~1e-4 m near zero distance


def furthest_point_sample(xyz: torch.Tensor, npoint: int) -> torch.Tensor:
    """Farthest point sampling. xyz (B, N, 3) float -> (B, npoint) int64 indices; the first is 0.

    Points with ``|p|^2 <= 1e-3`` are never chosen (after the forced index 0), as in
    the CUDA kernel. On CPU the loop runs in numpy (lower per-step overhead than torch).
    """
    if xyz.dim() != 3 or xyz.shape[-1] != 3:
        raise ValueError(f"xyz must have shape (B, N, 3), got {tuple(xyz.shape)}")
    if xyz.device.type == "cpu":
        pts = xyz.detach().float().numpy()
        out = np.stack([_fps_numpy(p, npoint) for p in pts])
        return torch.from_numpy(out)
    return furthest_point_sample_torch(xyz.detach(), npoint)


def _fps_numpy(p: np.ndarray, npoint: int) -> np.ndarray:
    """One cloud (N, 3) -> (npoint,) int64 farthest-point indices starting at 0."""
    n = len(p)
    idx = np.zeros(npoint, np.int64)
    dist = np.full(n, 1e10, np.float32)
    dist[(p * p).sum(1) <= _FPS_SKIP_SQNORM] = -1.0  # never selected
    x, y, z = (np.ascontiguousarray(p[:, i]) for i in range(3))  # column access is faster
    last = 0
    for j in range(1, npoint):
        d = (x - x[last]) ** 2 + (y - y[last]) ** 2 + (z - z[last]) ** 2
        np.minimum(dist, d, out=dist, where=dist >= 0)
        last = int(dist.argmax())
        idx[j] = last
    return idx


def furthest_point_sample_torch(xyz: torch.Tensor, npoint: int) -> torch.Tensor:
    """:func:`furthest_point_sample` in torch, batched, on any device (the GPU path): (B, N, 3) -> (B, npoint)."""
    b, n, _ = xyz.shape
    idx = torch.zeros(b, npoint, dtype=torch.long, device=xyz.device)
    dist = torch.full((b, n), 1e10, device=xyz.device, dtype=xyz.dtype)
    skip = (xyz * xyz).sum(-1) <= _FPS_SKIP_SQNORM
    dist[skip] = -1.0
    last = torch.zeros(b, dtype=torch.long, device=xyz.device)
    batch = torch.arange(b, device=xyz.device)
    for j in range(1, npoint):
        d = ((xyz - xyz[batch, last][:, None]) ** 2).sum(-1)
        dist = torch.where(skip, dist, torch.minimum(dist, d))
        last = dist.argmax(-1)
        idx[:, j] = last
    return idx


def index_points(points: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """Gather rows per batch. points (B, N, C), idx (B, *S) int64 -> (B, *S, C). Keeps autograd."""
    b = points.shape[0]
    flat = idx.reshape(b, -1)
    out = torch.gather(points, 1, flat[..., None].expand(-1, -1, points.shape[-1]))
    return out.reshape(*idx.shape, points.shape[-1])


def gather_operation(features: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """Channel-first gather. features (B, C, N), idx (B, M) -> (B, C, M)."""
    return torch.gather(features, 2, idx[:, None, :].expand(-1, features.shape[1], -1))


def grouping_operation(features: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """Channel-first grouping. features (B, C, N), idx (B, M, K) -> (B, C, M, K)."""
    b, c, _ = features.shape
    _, m, k = idx.shape
    out = torch.gather(features, 2, idx.reshape(b, 1, m * k).expand(-1, c, -1))
    return out.reshape(b, c, m, k)


def first_k_in_order(mask: torch.Tensor, nsample: int) -> torch.Tensor:
    """First ``nsample`` True columns of each row, in column order. mask (M, N) bool -> (M, nsample) int64.

    Missing slots repeat the row's first hit; a row without hits gives all zeros
    (the CUDA kernels' output starts as zeros and only fills on a hit).
    """
    m = mask.shape[0]
    rank = torch.cumsum(mask, dim=1, dtype=torch.int32)
    keep = mask & (rank <= nsample)
    rows, cols = keep.nonzero(as_tuple=True)
    out = torch.zeros(m, nsample, dtype=torch.long, device=mask.device)
    out[rows, rank[rows, cols].long() - 1] = cols
    count = rank[:, -1].clamp(max=nsample) if mask.shape[1] else torch.zeros(m, dtype=torch.int32, device=mask.device)
    slot = torch.arange(nsample, device=mask.device)
    return torch.where(slot[None] < count[:, None], out, out[:, :1])


def _first_k_ragged(lists: list, keep: np.ndarray | None, m: int, nsample: int) -> np.ndarray:
    """First ``nsample`` kept entries per row of ragged ascending index lists -> (m, nsample) int64.

    ``lists`` are m sorted index lists (a KD-tree's answer); ``keep`` (L,) bool filters
    their concatenation (None keeps all). Padding as in :func:`first_k_in_order`.
    """
    lens = np.fromiter((len(a) for a in lists), np.int64, m)
    cols = _flatten(lists, int(lens.sum()))
    rows = np.repeat(np.arange(m), lens)
    if keep is not None:
        rows, cols = rows[keep], cols[keep]
    return first_k_of_pairs(rows, cols, m, nsample)


def first_k_of_pairs(rows: np.ndarray, cols: np.ndarray, m: int, nsample: int) -> np.ndarray:
    """(L,) centre and (L,) point indices, sorted by centre, then point -> (m, nsample) int64: each
    centre's first ``nsample`` points, padded as in :func:`first_k_in_order`."""
    counts = np.bincount(rows, minlength=m)
    starts = np.cumsum(counts) - counts
    rank = np.arange(len(rows)) - starts[rows]
    sel = rank < nsample
    out = np.zeros((m, nsample), np.int64)
    out[rows[sel], rank[sel]] = cols[sel]
    slot = np.arange(nsample)
    return np.where(slot[None] < np.minimum(counts, nsample)[:, None], out, out[:, :1])


def first_ball_pairs(points: np.ndarray, centres: np.ndarray, radius: float, k: int,
                     keep=None, block: int = POINT_BLOCK) -> tuple[np.ndarray, np.ndarray]:
    """(centre, point) pairs within ``radius`` (float64 k-d tree test), sorted by centre, then point:
    for every centre at least its first ``k`` in point order (all when it has fewer).

    points (N, 3), centres (M, 3); ``keep(rows, cols) -> (L,) bool`` refilters the tree's pairs before
    they count (None keeps all). The points are searched in blocks of ``block`` in point order and a
    centre leaves the search once it has k, so a radius that holds many points does not pay for all of them.
    """
    from scipy.spatial import cKDTree

    P, C = np.asarray(points, np.float64), np.asarray(centres, np.float64)
    counts = np.zeros(len(C), np.int64)
    active = np.arange(len(C))
    rows_all, cols_all = [], []
    for start in range(0, len(P), block):
        pairs = cKDTree(C[active]).sparse_distance_matrix(cKDTree(P[start : start + block]), radius,
                                                          output_type="coo_matrix").tocsr()
        pairs.sort_indices()  # zero distances (a centre on a point) are kept as entries
        rows = np.repeat(active, np.diff(pairs.indptr))
        cols = pairs.indices.astype(np.int64) + start
        ok = pairs.data < radius if keep is None else keep(rows, cols)
        rows_all.append(rows[ok])
        cols_all.append(cols[ok])
        counts += np.bincount(rows_all[-1], minlength=len(C))
        active = np.nonzero(counts < k)[0]
        if len(active) == 0:
            break
    rows, cols = np.concatenate(rows_all), np.concatenate(cols_all)
    order = np.argsort(rows, kind="stable")  # blocks come in point order, and each block's columns are sorted
    return rows[order], cols[order]


def _flatten(lists: list, total: int) -> np.ndarray:
    """Concatenate ragged int lists into one (total,) int64 array (faster than per-list asarray)."""
    return np.fromiter(itertools.chain.from_iterable(lists), np.int64, count=total)


def _ball_lists(points: np.ndarray, centres: np.ndarray, radius: float) -> list:
    """Sorted in-ball index lists per centre (scipy KD-tree). The tree tests d <= r; callers refilter for <."""
    from scipy.spatial import cKDTree

    return list(cKDTree(points).query_ball_point(centres, radius, return_sorted=True))


def _chunks(m: int, n: int, chunk_elems: int) -> tuple[range, int]:
    step = max(1, chunk_elems // max(n, 1))
    return range(0, m, step), step


@torch.no_grad()
def ball_query(radius: float, nsample: int, xyz: torch.Tensor, new_xyz: torch.Tensor) -> torch.Tensor:
    """Ball query. xyz (B, N, 3), new_xyz (B, M, 3) -> (B, M, nsample) int64.

    A point is in range when its squared distance is < radius^2; the first
    ``nsample`` in range are kept in point order (see :func:`first_k_in_order`).
    """
    b, m, _ = new_xyz.shape
    r2 = radius * radius
    if xyz.device.type == "cpu":
        res = []
        for p, c in zip(xyz.float().numpy(), new_xyz.float().numpy()):
            def inside(rows, cols, p=p, c=c):  # the float32 test of the CUDA kernel
                return ((p[cols] - c[rows]) ** 2).sum(1) < r2
            rows, cols = first_ball_pairs(p, c, radius, nsample, keep=inside, block=POINT_BLOCK)
            res.append(first_k_of_pairs(rows, cols, m, nsample))
        return torch.from_numpy(np.stack(res))
    return ball_query_dense(radius, nsample, xyz, new_xyz)


def ball_query_dense(radius: float, nsample: int, xyz: torch.Tensor, new_xyz: torch.Tensor,
                     chunk_elems: int = CHUNK_ELEMS) -> torch.Tensor:
    """:func:`ball_query` with dense masks of about ``chunk_elems`` elements (any device; the GPU path)."""
    b, m, _ = new_xyz.shape
    r2 = radius * radius
    out = torch.empty(b, m, nsample, dtype=torch.long, device=xyz.device)
    starts, step = _chunks(m, xyz.shape[1], chunk_elems)
    for i in range(b):
        for s in starts:
            d2 = torch.cdist(new_xyz[i, s : s + step], xyz[i], compute_mode=_EXACT).square_()
            out[i, s : s + step] = first_k_in_order(d2 < r2, nsample)
    return out


@torch.no_grad()
def cylinder_query(
    radius: float,
    hmin: float,
    hmax: float | list[float],
    nsample: int,
    xyz: torch.Tensor,
    new_xyz: torch.Tensor,
    rot: torch.Tensor,
) -> torch.Tensor | list[torch.Tensor]:
    """Cylinder query along each query's rotation.

    xyz (B, N, 3), new_xyz (B, M, 3) centres, rot (B, M, 3, 3) -> (B, M, nsample) int64.
    A point p is in range when p' = R^T (p - c) has ``p'_y^2 + p'_z^2 < radius^2`` and
    ``hmin < p'_x < hmax``. With a list of ``hmax`` values the transform is shared and a
    list of index tensors comes back, one per value (graspnet's four depths).
    """
    hmaxs = [hmax] if isinstance(hmax, (int, float)) else list(hmax)
    b, m, _ = new_xyz.shape
    r2 = radius * radius
    if xyz.device.type == "cpu":
        res: list[list[np.ndarray]] = [[] for _ in hmaxs]
        reach = float(np.sqrt(r2 + max(hmin * hmin, max(h * h for h in hmaxs))))
        for p, c, R in zip(xyz.float().numpy(), new_xyz.float().numpy(), rot.float().numpy()):
            lists = _ball_lists(p, c, reach)  # every cylinder lies inside this ball
            lens = np.fromiter((len(a) for a in lists), np.int64, m)
            flat = _flatten(lists, int(lens.sum()))
            q = np.repeat(np.arange(m), lens)
            local = np.einsum("ld,ldk->lk", p[flat] - c[q], R[q])  # R^T (p - c)
            base = (local[:, 1] ** 2 + local[:, 2] ** 2 < r2) & (local[:, 0] > hmin)
            for k, h in enumerate(hmaxs):
                res[k].append(_first_k_ragged(lists, base & (local[:, 0] < h), m, nsample))
        outs = [torch.from_numpy(np.stack(r)) for r in res]
    else:
        outs = cylinder_query_dense(radius, hmin, hmaxs, nsample, xyz, new_xyz, rot)
    return outs[0] if isinstance(hmax, (int, float)) else outs


def cylinder_query_dense(
    radius: float, hmin: float, hmaxs: list[float], nsample: int, xyz: torch.Tensor, new_xyz: torch.Tensor, rot: torch.Tensor,
    chunk_elems: int = CHUNK_ELEMS,
) -> list[torch.Tensor]:
    """:func:`cylinder_query` (a list of ``hmaxs``) with dense masks of about ``chunk_elems`` elements
    (any device; the GPU path)."""
    b, m, _ = new_xyz.shape
    r2 = radius * radius
    outs = [torch.empty(b, m, nsample, dtype=torch.long, device=xyz.device) for _ in hmaxs]
    starts, step = _chunks(m, xyz.shape[1] * 3, chunk_elems)
    for i in range(b):
        for s in starts:
            c = new_xyz[i, s : s + step]  # (m', 3)
            R = rot[i, s : s + step]  # (m', 3, 3)
            # local = R^T (p - c) for every (query, point): (m', N, 3)
            local = torch.einsum("nd,mdk->mnk", xyz[i], R) - torch.einsum("md,mdk->mk", c, R)[:, None]
            base = (local[..., 1].square() + local[..., 2].square() < r2) & (local[..., 0] > hmin)
            for out, h in zip(outs, hmaxs):
                out[i, s : s + step] = first_k_in_order(base & (local[..., 0] < h), nsample)
    return outs


@torch.no_grad()
def three_nn(unknown: torch.Tensor, known: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Three nearest neighbours. unknown (B, n, 3), known (B, m, 3) -> dist (B, n, 3) m, idx (B, n, 3) int64."""
    b, n, _ = unknown.shape
    if unknown.device.type == "cpu":
        from scipy.spatial import cKDTree

        pairs = [cKDTree(k).query(u, k=3) for u, k in zip(unknown.float().numpy(), known.float().numpy())]
        dist_np = np.stack([d for d, _ in pairs]).astype(np.float32)
        idx_np = np.stack([j for _, j in pairs]).astype(np.int64)
        return torch.from_numpy(dist_np).to(unknown.dtype), torch.from_numpy(idx_np)
    return three_nn_dense(unknown, known)


@torch.no_grad()
def three_nn_dense(unknown: torch.Tensor, known: torch.Tensor,
                   chunk_elems: int = CHUNK_ELEMS) -> tuple[torch.Tensor, torch.Tensor]:
    """:func:`three_nn` with cdist + topk over blocks of about ``chunk_elems`` elements (any device; the GPU path)."""
    b, n, _ = unknown.shape
    dist = torch.empty(b, n, 3, dtype=unknown.dtype, device=unknown.device)
    idx = torch.empty(b, n, 3, dtype=torch.long, device=unknown.device)
    starts, step = _chunks(n, known.shape[1], chunk_elems)
    for i in range(b):
        for s in starts:
            d = torch.cdist(unknown[i, s : s + step], known[i], compute_mode=_EXACT)
            v, j = d.topk(3, dim=1, largest=False)
            dist[i, s : s + step], idx[i, s : s + step] = v, j
    return dist, idx


def three_interpolate(features: torch.Tensor, idx: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """Weighted sum of three neighbours. features (B, C, m), idx/weight (B, n, 3) -> (B, C, n). Keeps autograd."""
    grouped = grouping_operation(features, idx)  # (B, C, n, 3)
    return (grouped * weight[:, None]).sum(-1)


def inverse_distance_weights(dist: torch.Tensor, eps: float = 1e-8) -> torch.Tensor:
    """(B, n, 3) distances -> normalised inverse-distance weights (graspnet's 1 / (d + 1e-8))."""
    w = 1.0 / (dist + eps)
    return w / w.sum(-1, keepdim=True)
