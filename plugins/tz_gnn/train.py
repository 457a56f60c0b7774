"""Training of the gnn tracker: correspondence (L_c) + refinement (beta * L_Rt) on L-frame windows.

Each step takes one window (reference frame 0 + L-1 later frames). Side A of
every pair (0, j) is the K targets (frame-0 detections, jittered like given
labels) plus the frame-0 detections as context; side B is frame j's
detections. Labels: same object and, after moving the side-A grasp by the
object's motion, within 3 cm and 45 deg (flip-aware). The refiner gets, per
target, the top-1 pick of every frame (argmax of S, detached) and is
supervised with the target moved to that frame.

Resumable (``<work_dir>/last.pt`` holds weights, optimiser, rng, step); progress
is printed and logged to ``<work_dir>/train.log`` and a rerun recording.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from tracking_zoo.conventions import CORR_LABEL_ANGLE, CORR_LABEL_DIST, SAME_GRASP_ANGLE, SAME_GRASP_DIST
from tracking_zoo.devices import resolve_device
from tracking_zoo.geometry import pairwise_grasp_distance
from tracking_zoo.paths import resolve_path

from .settings import ModelConfig, TrackerConfig, TrainConfig

#: train.data values: the plugin's generator with primitives + its own sampler, or with the
#: object library's train set + the antipodal detector (see tz_gnn.synth.WindowGenerator), or
#: the moving_synth training stream + the antipodal detector (tz_gnn.stream_windows)
DATA_DESCRIPTIONS = {
    "own": "tz_gnn.synth (own generator: primitives, own sampler)",
    "own_antipodal": "tz_gnn.synth (own generator: library train set, antipodal detector)",
    "moving_synth": "tz_moving_synth.stream (train objects) + {detector} detector, via tz_gnn.stream_windows",
}
DATA_SOURCES = tuple(DATA_DESCRIPTIONS)
#: added to train.seed for the validation stream (other scenes than training's; its rng has the same seed)
VAL_SEED_OFFSET = 1_000_003


def tracker_config(config):
    """The :class:`TrackerConfig` of a composed training config's ``tracker:`` block (its ``name`` dropped)."""
    from omegaconf import OmegaConf

    block = OmegaConf.to_container(config.get("tracker", {}), resolve=True) or {}
    block.pop("name", None)
    return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(TrackerConfig), block))


def window_source(tcfg: TrainConfig, mcfg: ModelConfig, seed: int):
    """An object with ``window(rng) -> list[SynthFrame]`` for ``train.data``."""
    if tcfg.data == "moving_synth":
        from .stream_windows import StreamWindows

        return StreamWindows(mcfg.window, tcfg.grasps_per_frame, seed=seed, augment=tcfg.augment, frames=tcfg.stream_frames,
                             detector=dict(tcfg.detector), cache=tcfg.feature_cache, pool=tcfg.sequences,
                             consecutive=tcfg.rollout)
    if mcfg.detector_feature_dim or tcfg.rollout:
        from tracking_zoo.errors import ConfigError

        what = "tracker.model.detector_feature_dim > 0 trains on a detector's features" if mcfg.detector_feature_dim else \
            "train.rollout=true needs consecutive frames of a sequence"
        raise ConfigError(f"{what}: use train.data=moving_synth")
    from .synth import WindowGenerator

    return WindowGenerator(mcfg.window, tcfg.grasps_per_frame, library=tcfg.data == "own_antipodal")


def data_format_version(data: str) -> str:
    """The format version of a ``train.data`` source (recorded in the manifest)."""
    from .stream_windows import FORMAT_VERSION as STREAM
    from .synth import FORMAT_VERSION, FORMAT_VERSION_LIBRARY

    return {"own": FORMAT_VERSION, "own_antipodal": FORMAT_VERSION_LIBRARY, "moving_synth": STREAM}[data]


def _move(R, t, obj, poses_from, poses_to):
    """Move grasps (R (N,3,3), t (N,3), obj (N,)) with their objects from one frame to another."""
    R2, t2 = R.copy(), t.copy()
    for o in np.unique(obj):
        if o not in poses_from or o not in poses_to:  # 0 = table / unknown: not moved, never labelled
            continue
        T = poses_to[o] @ np.linalg.inv(poses_from[o])
        s = obj == o
        R2[s] = np.einsum("ij,njk->nik", T[:3, :3], R[s])
        t2[s] = t[s] @ T[:3, :3].T + T[:3, 3]
    return R2, t2


def _jitter(R, t, rng, dist=0.004, angle=np.deg2rad(4)):
    from scipy.spatial.transform import Rotation

    dR = Rotation.from_rotvec(rng.normal(size=(len(R), 3)) * angle / np.sqrt(3)).as_matrix()
    return R @ dR, t + rng.normal(size=t.shape) * dist / np.sqrt(3)


def _misplace(R, t, obj, dist, angle, rng):
    """Grasps (R (N,3,3), t (N,3)) moved by one random rigid error per object (obj (N,)): a rotation
    of about ``angle`` rad about the object's grasps' centroid and a shift of about ``dist`` m,
    what a follow estimate that is slightly off does to them."""
    from scipy.spatial.transform import Rotation

    R2, t2 = R.copy(), t.copy()
    for o in np.unique(obj):
        s = obj == o
        dR = Rotation.from_rotvec(rng.normal(size=3) * angle / np.sqrt(3)).as_matrix()
        c = t[s].mean(0)
        R2[s] = np.einsum("ij,njk->nik", dR, R[s])
        t2[s] = (t[s] - c) @ dR.T + c + rng.normal(size=3) * dist / np.sqrt(3)
    return R2, t2


def make_batch(frames, mcfg: ModelConfig, tcfg: TrainConfig, rng: np.random.Generator) -> dict:
    """Numpy window -> dict of torch tensors (see the module docstring)."""
    import torch

    L = len(frames)
    enc, crop = [], []
    for f in frames:
        for n, out in ((mcfg.encoder_points, enc), (mcfg.crop_points, crop)):
            idx = rng.choice(len(f.points), n, replace=len(f.points) < n)
            out.append(np.concatenate([f.points[idx], f.colors[idx]], 1))
    f0 = frames[0]
    K = tcfg.targets
    on_obj = np.nonzero(f0.grasp_obj > 0)[0]
    if len(on_obj) == 0:
        raise RuntimeError("no grasp on an object in the reference frame")
    pick = on_obj[rng.choice(len(on_obj), K, replace=len(on_obj) < K)]
    tR, tt = _jitter(f0.grasp_R[pick], f0.grasp_t[pick], rng)
    tobj = f0.grasp_obj[pick]
    A_R = np.concatenate([tR, f0.grasp_R])
    A_t = np.concatenate([tt, f0.grasp_t])
    A_obj = np.concatenate([tobj, f0.grasp_obj])
    labels, admissible, gt_R, gt_t, place_R, place_t, move_R, move_t = [], [], [], [], [], [], [], []
    for f in frames[1:]:
        mR, mt = _move(A_R, A_t, A_obj, f0.obj_poses, f.obj_poses)
        move_R.append(mR)
        move_t.append(mt)
        if tcfg.follow_noise_t > 0 or tcfg.follow_noise_deg > 0:
            pR, pt = _misplace(mR, mt, A_obj, tcfg.follow_noise_t, np.deg2rad(tcfg.follow_noise_deg), rng)
            place_R.append(pR)
            place_t.append(pt)
        dt, dR = pairwise_grasp_distance(mt, mR, f.grasp_t, f.grasp_R)
        same = (A_obj[:, None] == f.grasp_obj[None, :]) & (A_obj[:, None] > 0)
        labels.append(same & (dt <= CORR_LABEL_DIST) & (dR <= CORR_LABEL_ANGLE))
        admissible.append(same[:K] & (dt[:K] <= SAME_GRASP_DIST) & (dR[:K] <= SAME_GRASP_ANGLE))
        gt_R.append(mR[:K])
        gt_t.append(mt[:K])
    T = lambda a: torch.as_tensor(np.asarray(a), dtype=torch.float32)  # noqa: E731
    follow = {"place_R": T(np.stack(place_R)), "place_t": T(np.stack(place_t))} if place_R else {}
    if tcfg.rollout:  # the rows moved with their objects, and their objects: the rollout places them from picks
        follow.update(move_R=T(np.stack(move_R)), move_t=T(np.stack(move_t)), rows_obj=torch.as_tensor(A_obj))
        if not place_R:
            follow.update(place_R=follow["move_R"], place_t=follow["move_t"])
    feats = {}
    if mcfg.detector_feature_dim:  # the detector's own seed and global features stand in for the encoder's
        if any(f.seed_features is None or f.global_feature is None for f in frames):
            from tracking_zoo.errors import ConfigError

            raise ConfigError("tracker.model.detector_feature_dim > 0 needs a train.detector that gives seed and global features")
        feats = {"seeds": T(np.stack([f.seed_features for f in frames])), "glob": T(np.stack([f.global_feature for f in frames])),
                 "t_seeds": T(f0.seed_features[pick])[None]}
    return {
        # (L-1, K+M, 3, 3), (L-1, K+M, 3): where the hybrid pipeline would place the reference side;
        # with train.rollout also move_R / move_t (the same shapes) and rows_obj (K+M,)
        **follow,
        **feats,  # (L, M, C), (L, C), (1, K, C): the detector's features (a target takes its frame-0 grasp's)
        "enc": T(np.stack(enc)),
        "crop": T(np.stack(crop)),
        "R": T(np.stack([f.grasp_R for f in frames])),
        "t": T(np.stack([f.grasp_t for f in frames])),
        "tR": T(tR)[None],
        "tt": T(tt)[None],
        "labels": torch.as_tensor(np.stack(labels)),
        "admissible": torch.as_tensor(np.stack(admissible)),
        "gt_R": T(np.stack(gt_R)),  # (L-1, K, 3, 3)
        "gt_t": T(np.stack(gt_t)),
        "K": K,
        "L": L,
    }


def forward_window(net, b: dict, use_global: bool = True, refine: bool = True, use_pose: bool = True) -> dict:
    """Run the net on one window batch; returns S (L-1, K+M, M), picks (L-1, K) and refined poses."""
    import torch

    K, L = b["K"], b["L"]
    crop_xyz, crop_rgb = b["crop"][..., :3], b["crop"][..., 3:]
    if "seeds" in b:  # the detector's features: no encoder pass (its backbone stays frozen, its output cached)
        scene = scene0 = None
        det = {"det_seeds": b["seeds"], "det_glob": b["glob"]}
        det0 = {"det_seeds": b["seeds"][:1], "det_glob": b["glob"][:1]}
        det_t = {"det_seeds": b["t_seeds"], "det_glob": b["glob"][:1]}
    else:
        scene = net.features.encode(b["enc"][..., :3], b["enc"][..., 3:])
        scene0 = type(scene)(scene.seed_xyz[:1], scene.seeds[:1], scene.glob[:1])
        det = det0 = det_t = {}
    fg = net.features(scene, crop_xyz, crop_rgb, b["R"], b["t"], use_global, use_pose=use_pose, **det)  # (L, M, D)
    ft = net.features(scene0, crop_xyz[:1], crop_rgb[:1], b["tR"], b["tt"], use_global, use_pose=use_pose, **det_t)  # (1, K, D)
    if "place_R" in b:  # follow: reference parts with the pose code of where the tracker would place them
        x = torch.cat([net.features.parts(scene0, crop_xyz[:1], crop_rgb[:1], b["tR"], b["tt"], use_global, **det_t),
                       net.features.parts(scene0, crop_xyz[:1], crop_rgb[:1], b["R"][:1], b["t"][:1], use_global, **det0)], 1)
        if "move_R" in b:  # rollout: frame by frame, each placed by the picks of the frame before
            S = _rollout_scores(net, b, x, fg, use_pose)
        else:
            S = net.match(net.features.finish(x.expand(L - 1, -1, -1), b["place_R"], b["place_t"], use_pose), fg[1:])
    else:
        S = net.match(torch.cat([ft, fg[:1]], 1).expand(L - 1, -1, -1), fg[1:])
    out = {"S": S}
    picks = S[:, :K].detach().argmax(-1)  # (L-1, K)
    out["picks"] = picks
    ar = torch.arange(L - 1, device=S.device)[:, None]
    pR, pt = b["R"][1:][ar, picks], b["t"][1:][ar, picks]  # (L-1, K, ...)
    out["pick_R"], out["pick_t"] = pR, pt
    if refine:
        seq = fg[1:][ar, picks].transpose(0, 1)  # (K, L-1, D)
        rR, rt = net.refiner(ft[0], seq, pR.transpose(0, 1), pt.transpose(0, 1))
        out["ref_R"], out["ref_t"] = rR.transpose(0, 1), rt.transpose(0, 1)
    return out


def _rollout_scores(net, b: dict, x, fg, use_pose: bool):
    """Scores (L-1, K+M, M) of a rollout window: the reference parts x (1, K+M, P) get, in the first
    later frame, the pose code of ``place_*`` and in each next one that of where the network's own
    detached picks in the frame before put them (:func:`placed_at_picks`); fg (L, M, D) the frames' features."""
    import torch

    K = b["K"]
    out = []
    for i in range(b["L"] - 1):
        if i == 0:
            R, t = b["place_R"][0], b["place_t"][0]
        else:
            picks = out[-1][0, :K].detach().argmax(-1)
            R, t = placed_at_picks(b["place_R"][i], b["place_t"][i], b["move_R"][i], b["move_t"][i], b["rows_obj"],
                                   b["R"][i][picks], b["t"][i][picks])
        out.append(net.match(net.features.finish(x, R[None], t[None], use_pose), fg[1 + i : 2 + i]))
    return torch.cat(out)


def placed_at_picks(base_R, base_t, move_R, move_t, obj, pick_R, pick_t):
    """Where a tracker that picked (pick_R (K, 3, 3), pick_t (K, 3)) for the K targets places the
    reference side (K+M rows): each target at its pick; the other rows of an object with a target
    moved with the object's first target (its pick relative to where the object's true motion
    (move_R, move_t (K+M, ...)) took it); rows of other objects at base_R / base_t. obj (K+M,) the
    rows' objects. Returns (R (K+M, 3, 3), t (K+M, 3)), no gradient."""
    import torch

    K = len(pick_R)
    with torch.no_grad():
        R, t = base_R.clone(), base_t.clone()
        R[:K], t[:K] = pick_R, pick_t
        for o in torch.unique(obj[:K]):
            if int(o) <= 0:
                continue
            k = int(torch.nonzero(obj[:K] == o)[0, 0])
            ER = pick_R[k] @ move_R[k].T  # the object's placement error, as a world motion
            Et = pick_t[k] - ER @ move_t[k]
            s = obj == o
            s[:K] = False
            R[s] = ER @ move_R[s]
            t[s] = move_t[s] @ ER.T + Et
    return R, t


def evaluate(net, batches: list[dict], tcfg: TrainConfig, use_pose: bool = True) -> dict:
    """Val figures on fixed windows: top-1 within the 3 cm / 30 deg gate (docs/definitions.md), errors
    before / after refinement, and the lost threshold that maximises an MGTA-like proxy
    (1 - (FN + FP) / GT)."""
    import torch

    from .loss import contrastive_loss, rotation_angle

    hits, counted, best_scores, correct = 0, 0, [], []
    err = {"pick_t": [], "pick_r": [], "ref_t": [], "ref_r": []}
    losses = []
    net.eval()
    with torch.inference_mode():
        for b in batches:
            o = forward_window(net, b, use_pose=use_pose)
            losses.append(float(contrastive_loss(o["S"], b["labels"], tau=tcfg.tau)))
            K = b["K"]
            adm = b["admissible"]  # (L-1, K, M)
            has = adm.any(-1)
            ok = torch.gather(adm, 2, o["picks"][..., None])[..., 0]
            hits += int((ok & has).sum())
            counted += int(has.sum())
            best_scores.append(o["S"][:, :K].max(-1).values[has].flatten())
            correct.append(ok[has].flatten())
            sel = ok & has
            pairs = (("pick", o["pick_R"], o["pick_t"]), ("ref", o["ref_R"], o["ref_t"]))
            if sel.any():
                for tag, R, t in pairs:
                    dt = (t - b["gt_t"]).norm(dim=-1)[sel]
                    dr = rotation_angle(R, b["gt_R"])[sel]
                    err[f"{tag}_t"].append(dt)
                    err[f"{tag}_r"].append(dr)
    net.train()
    s = torch.cat(best_scores).cpu().numpy() if best_scores else np.zeros(0)
    c = torch.cat(correct).cpu().numpy() if correct else np.zeros(0, bool)
    best_th, best_proxy = -1.0, -np.inf
    for th in np.linspace(-1, 1, 81):
        out = s >= th
        fp = int((out & ~c).sum())
        fn = int((~out).sum() + (out & ~c).sum())
        proxy = 1 - (fp + fn) / max(len(s), 1)
        if proxy > best_proxy:
            best_th, best_proxy = float(th), proxy
    res = {
        "top1_within_gate": hits / max(counted, 1),
        "targets_counted": counted,
        "loss_c": float(np.mean(losses)),
        "lost_threshold": best_th,
        "mgta_proxy": float(best_proxy),
    }
    for k, v in err.items():
        if v:
            x = torch.cat(v)
            res[f"{k}_mean"] = float(x.mean() * (100 if k.endswith("_t") else 180 / math.pi))
    return res


def validate(net, batches: list[dict], tcfg: TrainConfig) -> dict:
    """:func:`evaluate`, plus the same figures without the pose code under ``nopose`` when training drops it."""
    res = evaluate(net, batches, tcfg)
    if tcfg.pose_dropout > 0:
        res["nopose"] = evaluate(net, batches, tcfg, use_pose=False)
    return res


def train(config) -> Path:
    """Train from a composed config (``train:`` and ``tracker:`` blocks); returns the checkpoint path."""
    import torch
    from omegaconf import OmegaConf

    from tracking_zoo.runs import git_commit

    from .checkpoint import save_checkpoint
    from .loss import contrastive_loss, transformation_loss
    from .model import GnnNet, count_parameters

    try:
        from tracking_zoo.config import validate_train_block
    except ImportError:  # the core's config module is optional here
        tcfg: TrainConfig = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(TrainConfig), config.get("train", {})))
    else:
        tcfg = validate_train_block(config, TrainConfig)
    mcfg = tracker_config(config).model
    if tcfg.num_threads:
        torch.set_num_threads(tcfg.num_threads)
    device = str(resolve_device(tcfg.device, "train.device"))
    if device != "cpu":
        print(f"note: training runs the model on {device}; batches are built on the CPU")
    torch.manual_seed(tcfg.seed)
    work = resolve_path(tcfg.work_dir)
    work.mkdir(parents=True, exist_ok=True)
    out_path = resolve_path(tcfg.out)
    net = GnnNet(mcfg)
    opt = torch.optim.AdamW(net.parameters(), lr=tcfg.lr, weight_decay=tcfg.weight_decay)
    rng = np.random.default_rng(tcfg.seed)
    step, wall_before = 0, 0.0
    history: list[dict] = []
    phases: list[dict] = []
    stretches: list[dict] = []  # one entry per process that trained: its steps, wall time and last val figures
    last = work / "last.pt"
    if tcfg.resume and last.is_file():
        st = torch.load(last, map_location="cpu", weights_only=False)
        if st["arch"] != asdict(mcfg):
            from tracking_zoo.errors import CheckpointError

            raise CheckpointError(f"{last} was trained with another architecture; remove it or set train.resume=false")
        net.load_state_dict(st["state_dict"])
        opt.load_state_dict(st["optimizer"])
        rng.bit_generator.state = st["rng"]
        step, wall_before, history = st["step"], st["wall_s"], st.get("history", [])
        phases = st.get("phases", [{"data": "own", "from_step": 0}])
        stretches = st.get("stretches", [])
        print(f"resumed from {last} at step {step}")
    elif tcfg.init:
        from .checkpoint import load_checkpoint

        payload, man = load_checkpoint(resolve_path(tcfg.init), asdict(mcfg))
        net.load_state_dict(payload["state_dict"])
        step, wall_before = int(man.get("steps", 0)), float(man.get("wall_time_s", 0.0))
        phases = list(man.get("data", {}).get("phases", []))
        stretches = list(man.get("stretches", []))
        print(f"started from {tcfg.init} (step {step}, {wall_before / 3600:.2f} h of training so far)")
    phase = {"data": tcfg.data}
    if tcfg.follow_noise_t > 0 or tcfg.follow_noise_deg > 0:  # follow-style windows are a phase of their own
        phase.update(follow_noise_t=tcfg.follow_noise_t, follow_noise_deg=tcfg.follow_noise_deg)
    if tcfg.rollout:
        phase["rollout"] = True
    if not phases or {k: v for k, v in phases[-1].items() if k != "from_step"} != phase:
        phases.append({**phase, "from_step": step})
    stretch = {"from_step": step, "to_step": step, "wall_s": 0.0, "device": device, "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
    stretches.append(stretch)
    net.to(device)
    gen = window_source(tcfg, mcfg, tcfg.seed)
    vgen = window_source(tcfg, mcfg, tcfg.seed + VAL_SEED_OFFSET)  # another stream of scenes
    vrng = np.random.default_rng(tcfg.seed + VAL_SEED_OFFSET)
    val = []
    while len(val) < tcfg.val_windows:
        try:
            val.append(make_batch(vgen.window(vrng), mcfg, tcfg, vrng))
        except RuntimeError:  # a scene where nothing graspable is visible
            continue
    log = open(work / "train.log", "a")
    rec = None
    try:
        import rerun as rr

        rec = rr.RecordingStream("tz-train-gnn")
        rec.save(str(work / f"train-{step:06d}.rrd"))
    except Exception as exc:  # the recording is a convenience; training goes on without it
        print(f"note: no rerun recording ({exc})")
    print(f"gnn: {count_parameters(net)} parameters, device {device}, from step {step} to {tcfg.steps}")

    def save_all(final_val: dict | None) -> None:
        stretch.update(to_step=step, wall_s=round(time.time() - t0, 1))
        if final_val is not None:
            stretch["val"] = {k: final_val[k] for k in ("top1_within_gate", "mgta_proxy", "pick_t_mean", "pick_r_mean",
                                                        "ref_t_mean", "ref_r_mean") if k in final_val}
        payload = {"state_dict": {k: v.cpu() for k, v in net.state_dict().items()}, "arch": asdict(mcfg)}
        torch.save({**payload, "optimizer": opt.state_dict(), "rng": rng.bit_generator.state, "step": step,
                    "wall_s": wall_before + time.time() - t0, "history": history, "phases": phases, "stretches": stretches},
                   work / "last.tmp")
        (work / "last.tmp").replace(last)
        if final_val is not None:
            recent = history[-50:]
            manifest = {
                "config": {"model": asdict(mcfg), "train": asdict(tcfg)},
                "data": {"source": DATA_DESCRIPTIONS[tcfg.data].format(detector=tcfg.detector.get("name", "antipodal")),
                         "sequences": tcfg.sequences or "a new one each time", "phases": phases,
                         "format_version": data_format_version(tcfg.data)},
                "git_commit": git_commit(),
                "steps": step,
                "wall_time_s": round(wall_before + time.time() - t0, 1),
                "stretches": stretches,
                "device": device,
                "parameters": count_parameters(net),
                "final_losses": {k: float(np.mean([h[k] for h in recent])) for k in ("loss", "loss_c", "loss_rt")} if recent else {},
                "val": final_val,
                "lost_threshold": final_val["lost_threshold"],
                "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
            }
            save_checkpoint(out_path, payload, manifest)

    t0 = time.time()
    val_res: dict = {}
    t_last = time.time()
    try:  # Ctrl-C stops early and still evaluates and ships what was reached
        while step < tcfg.steps and wall_before + time.time() - t0 < tcfg.max_hours * 3600:
            try:
                b = make_batch(gen.window(rng), mcfg, tcfg, rng)
            except RuntimeError:  # nothing graspable in view: draw another scene
                continue
            if device != "cpu":
                b = {k: (v.to(device) if hasattr(v, "to") else v) for k, v in b.items()}
            use_global = not (rng.random() < tcfg.global_dropout)
            do_ref = step >= tcfg.refine_after
            use_pose = not (rng.random() < tcfg.pose_dropout)
            o = forward_window(net, b, use_global, refine=do_ref, use_pose=use_pose)
            loss_c = contrastive_loss(o["S"], b["labels"], tau=tcfg.tau)
            loss_rt = torch.zeros((), device=device)
            if do_ref:
                mask = (o["pick_t"] - b["gt_t"]).norm(dim=-1) < tcfg.refine_gate  # picks near the truth
                loss_rt = transformation_loss(o["ref_R"], o["ref_t"], b["gt_R"], b["gt_t"], mask)
            loss = loss_c + tcfg.beta * loss_rt
            opt.zero_grad()
            loss.backward()
            torch.nn.utils.clip_grad_norm_(net.parameters(), 1.0)
            opt.step()
            step += 1
            history.append({"step": step, "loss": float(loss.detach()), "loss_c": float(loss_c.detach()),
                            "loss_rt": float(loss_rt.detach())})
            if len(history) > 2000:
                history = history[-2000:]
            if rec is not None:
                rec.set_time("step", sequence=step)
                for k in ("loss", "loss_c", "loss_rt"):
                    rec.log(f"train/{k}", rr.Scalars(history[-1][k]))
            if step % tcfg.log_every == 0:
                recent = history[-tcfg.log_every :]
                dt = (time.time() - t_last) / tcfg.log_every
                t_last = time.time()
                line = (f"step {step} loss {np.mean([h['loss'] for h in recent]):.4f} "
                        f"c {np.mean([h['loss_c'] for h in recent]):.4f} rt {np.mean([h['loss_rt'] for h in recent]):.4f} "
                        f"{dt:.2f} s/step wall {(wall_before + time.time() - t0) / 60:.1f} min")
                print(line, flush=True)
                log.write(line + "\n")
                log.flush()
            if step % tcfg.val_every == 0:
                val_res = validate(net, [{k: (v.to(device) if hasattr(v, "to") else v) for k, v in vb.items()} for vb in val], tcfg)
                line = "val " + json.dumps({"step": step, **val_res})
                print(line, flush=True)
                log.write(line + "\n")
                log.flush()
                if rec is not None:
                    rec.log("val/top1_within_gate", rr.Scalars(val_res["top1_within_gate"]))
                save_all(val_res)
            elif step % tcfg.save_every == 0:
                save_all(None)
    except KeyboardInterrupt:
        print(f"interrupted at step {step}; evaluating and saving", flush=True)
    val_res = validate(net, [{k: (v.to(device) if hasattr(v, "to") else v) for k, v in vb.items()} for vb in val], tcfg)
    print("val " + json.dumps({"step": step, **val_res}), flush=True)
    save_all(val_res)
    log.close()
    if rec is not None:
        rec.flush()
    return out_path
