"""Training the geometric refiner (``geo_refine.py``): ``python -m tz_gnn.geo_refine_train [key=value ...]``.

Data: sequences of the moving_synth dataset's training stream (``Dataset.training_sequence``: train
objects, never a benchmark's). In
each, grasp-like frames on the objects of a few reference frames are targets (``surface_grasps``); for
later frames their true poses follow from the objects' poses (ground truth, used only here for
the labels). A sample is the target's reference crop (as the tracker keeps it: ``align.py``'s
neighbourhood) and the later frame's points around the true pose, in its frame. At every step
each sample's output is the truth moved by a random error (up to ``max_error_cm`` and
``max_error_deg``; the tracker tries both gripper flips of an output), the current crop is cut around that output, and the
refiner learns the correction back (SmoothL1 on the translation, the nearer of the two flips
for the rotation), with the soft correspondences and inlier weights supervised by the truth.
Samples are made once per sequence (``--make i/n``: every n-th sequence, one process per core)
into ``$TRACKING_ZOO_DATA/gnn_features/geo_refine/``; training (without ``--make``) reads them and
writes the checkpoint with its manifest (every stretch, its steps, wall time and val figures).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracking_zoo.interfaces import Dataset, TrainingStream

DATA_VERSION = "geo-refine-1"
REF_FRAMES = 3  # reference frames per sequence
LATER = 4  # later frames per target
TARGETS = 16  # targets per reference frame
CUR_KEEP = 1024  # points kept around each true pose (cropped again around the perturbed output)
REF_KEEP = 256  # points kept of each reference crop (POINTS of them drawn at each step)


@dataclass
class GeoTrainConfig:
    """Options of a geometric refiner training stretch (``key=value`` on the command line)."""

    out: str = "checkpoints/gnn_geo_refiner/refiner.pt"
    sequences: int = 64  # training-stream sequences 0 .. n-1
    val_sequences: int = 6  # sequences VAL_FROM .. VAL_FROM+n-1, never trained on
    steps: int = 10000  # this stretch's steps (the learning rate falls over them, cosine)
    max_minutes: float = 40.0  # stop (and save) after this wall time
    batch: int = 32
    lr: float = 1e-3
    width: int = 64  # the per-point descriptors
    max_error_cm: float = 5.0  # the refinement loss's gate (train.refine_gate) and the errors corrected
    max_error_deg: float = 60.0
    align_radius: float = 0.06  # m; as tracker.inputs.neighbourhood_radius, the reference crop
    align_voxel: float = 0.005  # m; as tracker.inputs.neighbourhood_voxel
    iterations: int = 3  # corrections reported at val (after 1 and after this many)
    val_every: int = 1000
    seed: int = 0
    threads: int = 2
    beside: str = ""  # what else ran on the machine (recorded with the stretch)


VAL_FROM = 100000


def data_dir() -> Path:
    """Where the samples live: ``$TRACKING_ZOO_DATA/gnn_features/geo_refine/<version>/``."""
    from tracking_zoo.paths import data_root

    return data_root() / "gnn_features" / "geo_refine" / DATA_VERSION


#: The training stream the samples come from: the dataset's ``train`` objects, 40-frame sequences.
STREAM = TrainingStream(objects="train", frames=40, seed=0)


def surface_grasps(points: np.ndarray, point_ids: np.ndarray, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """n grasp-like frames (n, 4, 4) on the objects of a cloud (N, 3) with its point ids (N,), and their
    objects (n,): each at a random object point, its centre 0.5-2 cm inside along the surface normal,
    its approach axis into the surface within 20 deg and its closing axis at random about it (the
    refiner learns a local registration, so any frame fixed to the object serves; no detector needed)."""
    import open3d as o3d

    from tracking_zoo.geometry import make_pose

    on = np.nonzero(point_ids > 0)[0]
    if len(on) < 50:
        return np.zeros((0, 4, 4)), np.zeros(0, np.int64)
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, dtype=np.float64)))
    pick = rng.choice(on, min(n, len(on)), replace=False)
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=0.01, max_nn=30))
    normals = np.asarray(pcd.normals)[pick]
    p = np.asarray(points, dtype=np.float64)[pick]
    normals *= np.where((normals * p).sum(1) > 0, -1.0, 1.0)[:, None]  # towards the camera (at the origin)
    a = -normals + np.tan(np.deg2rad(20)) * rng.uniform(0, 1, (len(p), 1)) * _unit_perp(-normals, rng)
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = _unit_perp(a, rng)
    R = np.stack([a, b, np.cross(a, b)], -1)
    return make_pose(R, p + a * rng.uniform(0.005, 0.02, (len(p), 1))), np.asarray(point_ids)[pick].astype(np.int64)


def _unit_perp(v: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Random unit vectors (n, 3) perpendicular to the unit vectors v (n, 3)."""
    r = rng.normal(size=v.shape)
    r -= (r * v).sum(1, keepdims=True) * v
    return r / np.linalg.norm(r, axis=1, keepdims=True)


def make_sequence(index: int, cfg: GeoTrainConfig, dataset: Dataset, out: Path) -> int:
    """Samples of sequence ``index`` of ``dataset``'s training stream (:data:`STREAM`) into ``out``
    (npz: ref (S, REF_KEEP, 3), cur (S, CUR_KEEP, 3), both float32 in the reference / true grasp's
    frame); returns S."""
    from tracking_zoo.geometry import transform_points

    from .align import ReferenceAligner
    from .geo_refine import CUR_RADIUS, crop_in_frame

    seq = dataset.training_sequence(STREAM, index)
    rng = np.random.default_rng(index)
    points = seq.points  # (T, N, 3) m, each frame's camera
    T = len(points)
    cams, P, ids = seq.camera_poses, seq.truth.object_poses, np.asarray(seq.truth.object_ids)
    refs, curs = [], []
    for i in range(0, T - 1, max(1, T // REF_FRAMES))[:REF_FRAMES]:
        pts_i = points[i]
        G, obj = surface_grasps(pts_i, seq.truth.point_object_ids[i], TARGETS, rng)
        if not len(G):
            continue
        aligner = ReferenceAligner(pts_i, G[:, :3, 3], cfg.align_radius, cfg.align_voxel, 0.015)
        later = {}
        for g, o, src in zip(G, obj, aligner.sources):
            ref_pts = np.asarray(src.points)
            if len(ref_pts) < 10:
                continue
            ref = crop_in_frame(ref_pts, g, cfg.align_radius + 1e-6, REF_KEEP, rng)
            k = int(np.nonzero(ids == o)[0][0])
            for j in rng.choice(np.arange(i + 1, T), min(LATER, T - 1 - i), replace=False):
                C = np.linalg.inv(cams[i]) @ cams[j]
                if j not in later:
                    later[j] = aligner.surroundings(transform_points(C, points[j]))
                truth = C @ P[j, k] @ np.linalg.inv(P[i, k]) @ g
                cur = crop_in_frame(later[j], truth, CUR_RADIUS + cfg.max_error_cm / 100, CUR_KEEP, rng)
                if ref is not None and cur is not None:
                    refs.append(ref)
                    curs.append(cur)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp.npz")
    np.savez(tmp, ref=np.asarray(refs, np.float32).reshape(-1, REF_KEEP, 3), cur=np.asarray(curs, np.float32).reshape(-1, CUR_KEEP, 3))
    tmp.rename(out)
    return len(refs)


def make(cfg: GeoTrainConfig, part: int, parts: int) -> None:
    """Make this part's share of the training and val sequences' samples (those not made yet)."""
    from .stream_windows import training_dataset

    dataset = training_dataset()
    indices = list(range(cfg.sequences)) + list(range(VAL_FROM, VAL_FROM + cfg.val_sequences))
    for index in indices[part::parts]:
        path = data_dir() / f"seq_{index:06d}.npz"
        if path.is_file():
            continue
        t = time.time()
        n = make_sequence(index, cfg, dataset, path)
        print(f"sequence {index}: {n} samples ({time.time() - t:.1f} s)", flush=True)


def _load(indices) -> tuple[np.ndarray, np.ndarray]:
    from tracking_zoo.errors import InputError

    refs, curs = [], []
    for index in indices:
        path = data_dir() / f"seq_{index:06d}.npz"
        if not path.is_file():
            raise InputError(f"{path}: no samples; make them first (python -m tz_gnn.geo_refine_train --make 0/1)")
        with np.load(path) as z:
            refs.append(z["ref"])
            curs.append(z["cur"])
    return np.concatenate(refs), np.concatenate(curs)


def random_errors(n: int, cfg: GeoTrainConfig, gen):
    """n random output errors E (n, 4, 4) torch: the output is the truth @ E (up to max_error_cm /
    max_error_deg; the tracker tries both gripper flips of an output, so no flip here)."""
    import roma
    import torch

    axis = torch.nn.functional.normalize(torch.randn(n, 3, generator=gen), dim=-1)
    ang = torch.rand(n, 1, generator=gen) * np.deg2rad(cfg.max_error_deg)
    R = roma.rotvec_to_rotmat(axis * ang)
    tdir = torch.nn.functional.normalize(torch.randn(n, 3, generator=gen), dim=-1)
    t = tdir * torch.rand(n, 1, generator=gen) * cfg.max_error_cm / 100
    E = torch.eye(4).repeat(n, 1, 1)
    E[:, :3, :3], E[:, :3, 3] = R, t
    return E


def crops_at(cur_truth, E, gen):
    """The current crops (B, POINTS, 3) around outputs truth @ E (B, 4, 4), in the output's frame,
    from the points around the truth cur_truth (B, CUR_KEEP, 3) in the truth's frame."""
    import torch

    from .geo_refine import CUR_RADIUS, POINTS

    R, t = E[:, :3, :3], E[:, :3, 3]
    local = torch.einsum("bji,bnj->bni", R, cur_truth - t[:, None])  # E^-1 applied
    inside = (local.norm(dim=-1) <= CUR_RADIUS).float() + 1e-6  # (B, N); a crop never comes out empty
    idx = torch.multinomial(inside, POINTS, replacement=True, generator=gen)
    return torch.gather(local, 1, idx[..., None].expand(-1, -1, 3))


def correction_loss(Rp, tp, E, rot_weight: float = 5.0):
    """SmoothL1 of the translation (cm) + rot_weight x the squared rotation error (Frobenius) to the
    nearer flip of the true correction E^-1 (E (B, 4, 4)): (B,). The weight puts 30 deg (0.54 before it)
    on a par with 3 cm (about 2.6)."""
    import torch

    Rt = E[:, :3, :3].transpose(1, 2)
    tt = -torch.einsum("bij,bj->bi", Rt, E[:, :3, 3])
    F = torch.diag(torch.tensor([1.0, -1.0, -1.0]))
    lr = torch.minimum(((Rp - Rt) ** 2).sum((1, 2)), ((Rp - Rt @ F) ** 2).sum((1, 2)))
    lt = torch.nn.functional.smooth_l1_loss(tp * 100, tt * 100, reduction="none").sum(-1)
    return lt + rot_weight * lr


MATCH_DIST = 0.0075  # m; a reference point whose true place has a current point this near is an inlier


def step_loss(net, ref, cur_truth, E, gen):
    """The loss (scalar) of one pass of the refiner on outputs truth @ E (B, 4, 4), and its
    correction (R (B, 3, 3), t (B, 3)): cross-entropy of each inlier reference point's soft match
    against the current point nearest its true place, binary cross-entropy of the inlier logits, and
    ``correction_loss`` of the motion."""
    import torch
    import torch.nn.functional as F

    cur = crops_at(cur_truth, E, gen)
    R, t, S, logits = net(ref, cur)
    Rt = E[:, :3, :3].transpose(1, 2)
    true_place = torch.einsum("bij,bnj->bni", Rt, ref - E[:, None, :3, 3])  # E^-1 carries ref into cur's frame
    d, j = torch.cdist(true_place, cur).min(-1)  # (B, N)
    inlier = d <= MATCH_DIST
    lc = F.cross_entropy(S[inlier], j[inlier]) if inlier.any() else S.sum() * 0
    lw = F.binary_cross_entropy_with_logits(logits, inlier.float())
    return lc + lw + correction_loss(R, t, E).mean(), R, t


def compose(E, Rp, tp):
    """The remaining error after a correction: E @ make_pose(Rp, tp) (B, 4, 4)."""
    import torch

    D = torch.eye(4).repeat(len(E), 1, 1)
    D[:, :3, :3], D[:, :3, 3] = Rp, tp
    return E @ D


def error_figures(E) -> dict:
    """Share within 3 cm / 30 deg, mean cm and deg (flip-symmetric) of output errors E (B, 4, 4)."""
    from tracking_zoo.geometry import grasp_rotation_distance

    E = E.double().numpy()
    dt = np.linalg.norm(E[:, :3, 3], axis=1) * 100
    dr = np.rad2deg(grasp_rotation_distance(E[:, :3, :3], np.tile(np.eye(3), (len(E), 1, 1))))
    return {"right": float(((dt <= 3) & (dr <= 30)).mean()), "cm": float(dt.mean()), "deg": float(dr.mean())}


def validate(net, ref, cur, cfg: GeoTrainConfig) -> dict:
    """Figures before and after 1 and ``iterations`` corrections on fixed random errors of the val samples."""
    import torch

    gen = torch.Generator().manual_seed(12345)
    E = random_errors(len(ref), cfg, gen)
    out = {"before": error_figures(E)}
    with torch.no_grad():  # not inference_mode: roma keeps a tensor made in its first call for later backward passes
        for it in range(1, cfg.iterations + 1):
            Rp, tp = net(ref, crops_at(cur, E, gen))[:2]
            E = compose(E, Rp, tp)
            if it in (1, cfg.iterations):
                out[f"after_{it}"] = error_figures(E)
    return out


def train(cfg: GeoTrainConfig) -> Path:
    """One stretch (from the checkpoint at ``out`` when there is one); returns the checkpoint path."""
    import torch

    from tracking_zoo.paths import resolve_path
    from tracking_zoo.runs import git_commit

    from .checkpoint import load_checkpoint, save_checkpoint
    from .geo_refine import POINTS, GeoRefiner

    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    out = resolve_path(cfg.out)
    ref_np, cur_np = _load(range(cfg.sequences))
    vref, vcur = (torch.as_tensor(a) for a in _load(range(VAL_FROM, VAL_FROM + cfg.val_sequences)))
    vref = vref[:, : POINTS]  # the stored crops are random draws, so their first points are one too
    ref, cur = torch.as_tensor(ref_np), torch.as_tensor(cur_np)
    arch = {"width": cfg.width}
    net = GeoRefiner(cfg.width)
    steps0, stretches = 0, []
    if out.is_file():
        payload, manifest = load_checkpoint(out, arch)
        net.load_state_dict(payload["state_dict"])
        steps0, stretches = int(manifest.get("steps", 0)), list(manifest.get("stretches", []))
    opt = torch.optim.Adam(net.parameters(), lr=cfg.lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, max(1, cfg.steps), eta_min=0.05 * cfg.lr)  # over this stretch
    gen = torch.Generator().manual_seed(cfg.seed + steps0)
    print(f"{len(ref)} training samples, {len(vref)} val; start at step {steps0}", flush=True)
    print("val", json.dumps(validate(net.eval(), vref, vcur, cfg)), flush=True)
    t0, step, val = time.time(), steps0, {}
    while step < steps0 + cfg.steps and time.time() - t0 < cfg.max_minutes * 60:
        net.train()
        b = torch.randint(0, len(ref), (cfg.batch,), generator=gen)[:, None]
        b = (b, torch.randperm(ref.shape[1], generator=gen)[:POINTS])  # the stored crops hold more points
        E = random_errors(cfg.batch, cfg, gen)
        r, c = ref[b], cur[b[0][:, 0]]
        loss = step_loss(net, r, c, E, gen)[0]
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        step += 1
        if step % 100 == 0:
            print(f"step {step} loss {loss.item():.4f} ({time.time() - t0:.0f} s)", flush=True)
        if step % cfg.val_every == 0:
            val = validate(net.eval(), vref, vcur, cfg)
            print("val", json.dumps(val), flush=True)
    val = validate(net.eval(), vref, vcur, cfg)
    print("val", json.dumps(val), flush=True)
    stretches.append({"from_step": steps0, "to_step": step, "wall_s": round(time.time() - t0, 1), "device": "cpu",
                      "threads": cfg.threads, "beside": cfg.beside, "started": time.strftime("%Y-%m-%dT%H:%M:%S", time.localtime(t0)), "val": val})
    manifest = {"config": dataclasses.asdict(cfg), "arch": arch, "steps": step, "stretches": stretches,
                "wall_time_s": round(sum(s["wall_s"] for s in stretches), 1), "val": val, "git_commit": git_commit(),
                "data": {"version": DATA_VERSION, "source": "moving_synth's training stream (train objects), surface_grasps",
                         "sequences": cfg.sequences, "val_sequences": cfg.val_sequences, "samples": len(ref)},
                "parameters": sum(p.numel() for p in net.parameters())}
    save_checkpoint(out, {"state_dict": net.state_dict(), "arch": arch}, manifest)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description="make samples for / train the gnn tracker's geometric refiner")
    ap.add_argument("--make", metavar="i/n", help="make the samples of every n-th sequence from i (one process per core)")
    ap.add_argument("overrides", nargs="*", help="GeoTrainConfig fields, key=value")
    args = ap.parse_args()
    from omegaconf import OmegaConf

    from tracking_zoo.errors import ConfigError

    try:
        cfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(GeoTrainConfig), OmegaConf.from_dotlist(args.overrides)))
    except Exception as exc:  # omegaconf's own errors name the key
        raise ConfigError(f"geo_refine_train: {exc}") from None
    if args.make:
        try:
            i, n = (int(v) for v in args.make.split("/"))
        except ValueError:
            ap.error(f"--make {args.make}: expected i/n, e.g. 0/2")
        make(cfg, i, n)
    else:
        print(train(cfg))


if __name__ == "__main__":
    main()
