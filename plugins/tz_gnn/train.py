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
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tracking_zoo.conventions import CORR_LABEL_ANGLE, CORR_LABEL_DIST, SAME_GRASP_ANGLE, SAME_GRASP_DIST
from tracking_zoo.devices import resolve_device
from tracking_zoo.geometry import pairwise_grasp_distance
from tracking_zoo.paths import resolve_path

from .settings import ModelConfig, TrackerConfig, TrainConfig

#: train.data values: the plugin's generator with primitives + its own sampler, or with the
#: object library's train set + the antipodal detector (see tz_gnn.synth.WindowGenerator), or
#: the moving_synth dataset's training stream + a detector (tz_gnn.stream_windows)
DATA_DESCRIPTIONS = {
    "own": "tz_gnn.synth (own generator: primitives, own sampler)",
    "own_antipodal": "tz_gnn.synth (own generator: library train set, antipodal detector)",
    "moving_synth": "moving_synth's training stream (train objects) + {detector} detector, via tz_gnn.stream_windows",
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
                             consecutive=tcfg.rollout, dataset=tcfg.data)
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


def misplace(R, t, obj, dist, angle, rng):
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
            pR, pt = misplace(mR, mt, A_obj, tcfg.follow_noise_t, np.deg2rad(tcfg.follow_noise_deg), rng)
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


@dataclass
class _Run:
    """One training process: the net, its optimiser and rng, and what ``last.pt`` and the manifest record."""

    tcfg: TrainConfig
    mcfg: ModelConfig
    device: str
    work: Path
    out_path: Path
    net: Any
    opt: Any
    rng: np.random.Generator
    step: int = 0
    wall_before: float = 0.0  # training time of earlier processes, s
    history: list[dict] = field(default_factory=list)
    phases: list[dict] = field(default_factory=list)
    stretches: list[dict] = field(default_factory=list)  # one per process that trained: steps, wall time, last val
    t0: float = 0.0
    log: Any = None
    rec: Any = None

    @property
    def stretch(self) -> dict:
        """This process's entry of ``stretches``."""
        return self.stretches[-1]

    def wall(self) -> float:
        """Training time so far, all processes (s)."""
        return self.wall_before + time.time() - self.t0


def train(config) -> Path:
    """Train from a composed config (``train:`` and ``tracker:`` blocks); returns the checkpoint path.

    Phases: set up (a fresh net, or resumed from ``last.pt``, or started from ``train.init``), draw
    the fixed validation windows, run the steps (logging, validating and saving on their schedules;
    Ctrl-C ends them early), and a final validation and save.
    """
    from tracking_zoo.config import validate_train_block

    from .model import count_parameters

    tcfg: TrainConfig = validate_train_block(config, TrainConfig)
    run = _start(tcfg, tracker_config(config).model)
    gen = window_source(tcfg, run.mcfg, tcfg.seed)
    val = _val_batches(tcfg, run.mcfg)
    _open_logs(run)
    print(f"gnn: {count_parameters(run.net)} parameters, device {run.device}, from step {run.step} to {tcfg.steps}")
    run.t0 = time.time()
    try:  # Ctrl-C stops early and still evaluates and ships what was reached
        _steps(run, gen, val)
    except KeyboardInterrupt:
        print(f"interrupted at step {run.step}; evaluating and saving", flush=True)
    val_res = _validate_on(run, val)
    print("val " + json.dumps({"step": run.step, **val_res}), flush=True)
    _save(run, val_res)
    run.log.close()
    if run.rec is not None:
        run.rec.flush()
    return run.out_path


def _start(tcfg: TrainConfig, mcfg: ModelConfig) -> _Run:
    """The run's net, optimiser and rng (seeded by ``train.seed``), its state resumed from
    ``work_dir/last.pt`` or started from ``train.init``, this data's phase and this process's stretch."""
    import torch

    from .model import GnnNet

    if tcfg.num_threads:
        torch.set_num_threads(tcfg.num_threads)
    device = str(resolve_device(tcfg.device, "train.device"))
    if device != "cpu":
        print(f"note: training runs the model on {device}; batches are built on the CPU")
    torch.manual_seed(tcfg.seed)
    work = resolve_path(tcfg.work_dir)
    work.mkdir(parents=True, exist_ok=True)
    net = GnnNet(mcfg)
    opt = torch.optim.AdamW(net.parameters(), lr=tcfg.lr, weight_decay=tcfg.weight_decay)
    run = _Run(tcfg, mcfg, device, work, resolve_path(tcfg.out), net, opt, np.random.default_rng(tcfg.seed))
    last = work / "last.pt"
    if tcfg.resume and last.is_file():
        _resume(run, last)
    elif tcfg.init:
        _init_from(run, resolve_path(tcfg.init))
    _add_phase(run)
    run.stretches.append({"from_step": run.step, "to_step": run.step, "wall_s": 0.0, "device": device,
                          "started": time.strftime("%Y-%m-%dT%H:%M:%S")})
    net.to(device)
    return run


def _resume(run: _Run, last: Path) -> None:
    """Weights, optimiser, rng, step, wall time, history, phases and stretches from ``last.pt``."""
    import torch

    st = torch.load(last, map_location="cpu", weights_only=False)
    if st["arch"] != asdict(run.mcfg):
        from tracking_zoo.errors import CheckpointError

        raise CheckpointError(f"{last} was trained with another architecture; remove it or set train.resume=false")
    run.net.load_state_dict(st["state_dict"])
    run.opt.load_state_dict(st["optimizer"])
    run.rng.bit_generator.state = st["rng"]
    run.step, run.wall_before, run.history = st["step"], st["wall_s"], st.get("history", [])
    run.phases = st.get("phases", [{"data": "own", "from_step": 0}])
    run.stretches = st.get("stretches", [])
    print(f"resumed from {last} at step {run.step}")


def _init_from(run: _Run, path: Path) -> None:
    """Weights, steps, wall time, phases and stretches of a shipped checkpoint (the optimiser starts afresh)."""
    from .checkpoint import load_checkpoint

    payload, man = load_checkpoint(path, asdict(run.mcfg))
    run.net.load_state_dict(payload["state_dict"])
    run.step, run.wall_before = int(man.get("steps", 0)), float(man.get("wall_time_s", 0.0))
    run.phases = list(man.get("data", {}).get("phases", []))
    run.stretches = list(man.get("stretches", []))
    print(f"started from {run.tcfg.init} (step {run.step}, {run.wall_before / 3600:.2f} h of training so far)")


def _add_phase(run: _Run) -> None:
    """A new entry in ``phases`` when this run's data differ from the last phase's."""
    tcfg = run.tcfg
    phase: dict[str, Any] = {"data": tcfg.data}
    if tcfg.data == "moving_synth":  # the detector whose grasps make the windows (the oracle's read ground truth)
        from .stream_windows import detector_description

        phase["detector"] = detector_description(dict(tcfg.detector))
    if tcfg.follow_noise_t > 0 or tcfg.follow_noise_deg > 0:  # follow-style windows are a phase of their own
        phase.update(follow_noise_t=tcfg.follow_noise_t, follow_noise_deg=tcfg.follow_noise_deg)
    if tcfg.rollout:
        phase["rollout"] = True
    if not run.phases or {k: v for k, v in run.phases[-1].items() if k != "from_step"} != phase:
        run.phases.append({**phase, "from_step": run.step})


def _val_batches(tcfg: TrainConfig, mcfg: ModelConfig) -> list[dict]:
    """``train.val_windows`` fixed batches from another stream of scenes than training's."""
    vgen = window_source(tcfg, mcfg, tcfg.seed + VAL_SEED_OFFSET)
    vrng = np.random.default_rng(tcfg.seed + VAL_SEED_OFFSET)
    val: list[dict] = []
    while len(val) < tcfg.val_windows:
        try:
            val.append(make_batch(vgen.window(vrng), mcfg, tcfg, vrng))
        except RuntimeError:  # a scene where nothing graspable is visible
            continue
    return val


def _open_logs(run: _Run) -> None:
    """``work_dir/train.log`` (appended) and, when rerun is installed, a recording of the losses."""
    run.log = open(run.work / "train.log", "a")
    try:
        import rerun as rr

        run.rec = rr.RecordingStream("tz-train-gnn")
        run.rec.save(str(run.work / f"train-{run.step:06d}.rrd"))
    except Exception as exc:  # the recording is a convenience; training goes on without it
        print(f"note: no rerun recording ({exc})")


def _steps(run: _Run, gen, val: list[dict]) -> None:
    """Train until ``train.steps`` or ``train.max_hours``; log every ``log_every`` steps, validate and
    save every ``val_every``, save ``last.pt`` every ``save_every``."""
    tcfg = run.tcfg
    t_last = time.time()
    while run.step < tcfg.steps and run.wall() < tcfg.max_hours * 3600:
        try:
            b = make_batch(gen.window(run.rng), run.mcfg, tcfg, run.rng)
        except RuntimeError:  # nothing graspable in view: draw another scene
            continue
        _step(run, _on_device(b, run.device))
        if run.step % tcfg.log_every == 0:
            t_last = _log_losses(run, t_last)
        if run.step % tcfg.val_every == 0:
            val_res = _validate_on(run, val)
            _write_log(run, "val " + json.dumps({"step": run.step, **val_res}))
            if run.rec is not None:
                import rerun as rr

                run.rec.log("val/top1_within_gate", rr.Scalars(val_res["top1_within_gate"]))
            _save(run, val_res)
        elif run.step % tcfg.save_every == 0:
            _save(run, None)


def _on_device(b: dict, device: str) -> dict:
    """A batch's tensors moved to ``device``."""
    if device == "cpu":
        return b
    return {k: (v.to(device) if hasattr(v, "to") else v) for k, v in b.items()}


def _step(run: _Run, b: dict) -> None:
    """One optimiser step on batch ``b`` (global features and pose code dropped at their rates, the
    refinement loss from ``refine_after`` on); its losses go to ``history`` and the recording."""
    import torch

    from .loss import contrastive_loss, transformation_loss

    tcfg = run.tcfg
    use_global = not (run.rng.random() < tcfg.global_dropout)
    do_ref = run.step >= tcfg.refine_after
    use_pose = not (run.rng.random() < tcfg.pose_dropout)
    o = forward_window(run.net, b, use_global, refine=do_ref, use_pose=use_pose)
    loss_c = contrastive_loss(o["S"], b["labels"], tau=tcfg.tau)
    loss_rt = torch.zeros((), device=run.device)
    if do_ref:
        mask = (o["pick_t"] - b["gt_t"]).norm(dim=-1) < tcfg.refine_gate  # picks near the truth
        loss_rt = transformation_loss(o["ref_R"], o["ref_t"], b["gt_R"], b["gt_t"], mask)
    loss = loss_c + tcfg.beta * loss_rt
    run.opt.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(run.net.parameters(), 1.0)
    run.opt.step()
    run.step += 1
    run.history.append({"step": run.step, "loss": float(loss.detach()), "loss_c": float(loss_c.detach()),
                        "loss_rt": float(loss_rt.detach())})
    if len(run.history) > 2000:
        run.history = run.history[-2000:]
    if run.rec is not None:
        import rerun as rr

        run.rec.set_time("step", sequence=run.step)
        for k in ("loss", "loss_c", "loss_rt"):
            run.rec.log(f"train/{k}", rr.Scalars(run.history[-1][k]))


def _log_losses(run: _Run, t_last: float) -> float:
    """The mean losses of the last ``log_every`` steps and the time per step; returns now."""
    n = run.tcfg.log_every
    recent = run.history[-n:]
    mean = {k: np.mean([h[k] for h in recent]) for k in ("loss", "loss_c", "loss_rt")}
    now = time.time()
    _write_log(run, f"step {run.step} loss {mean['loss']:.4f} c {mean['loss_c']:.4f} rt {mean['loss_rt']:.4f} "
                    f"{(now - t_last) / n:.2f} s/step wall {run.wall() / 60:.1f} min")
    return now


def _write_log(run: _Run, line: str) -> None:
    print(line, flush=True)
    run.log.write(line + "\n")
    run.log.flush()


def _validate_on(run: _Run, val: list[dict]) -> dict:
    """:func:`validate` of the run's net on the fixed validation batches."""
    return validate(run.net, [_on_device(vb, run.device) for vb in val], run.tcfg)


def _save(run: _Run, final_val: dict | None) -> None:
    """``last.pt`` (to resume from); with ``final_val`` (a validation's figures) also the checkpoint and its manifest."""
    import torch

    from .checkpoint import save_checkpoint

    run.stretch.update(to_step=run.step, wall_s=round(time.time() - run.t0, 1))
    if final_val is not None:
        run.stretch["val"] = {k: final_val[k] for k in ("top1_within_gate", "mgta_proxy", "pick_t_mean", "pick_r_mean",
                                                        "ref_t_mean", "ref_r_mean") if k in final_val}
    payload = {"state_dict": {k: v.cpu() for k, v in run.net.state_dict().items()}, "arch": asdict(run.mcfg)}
    torch.save({**payload, "optimizer": run.opt.state_dict(), "rng": run.rng.bit_generator.state, "step": run.step,
                "wall_s": run.wall(), "history": run.history, "phases": run.phases, "stretches": run.stretches},
               run.work / "last.tmp")
    (run.work / "last.tmp").replace(run.work / "last.pt")
    if final_val is not None:
        save_checkpoint(run.out_path, payload, _manifest(run, final_val))


def _data_source(tcfg: TrainConfig) -> str:
    """The manifest's description of ``train.data`` (and its detector, saying when it reads ground truth)."""
    if tcfg.data != "moving_synth":
        return DATA_DESCRIPTIONS[tcfg.data]
    from .stream_windows import detector_description

    return DATA_DESCRIPTIONS[tcfg.data].format(detector=detector_description(dict(tcfg.detector)))


def _manifest(run: _Run, final_val: dict) -> dict:
    """The checkpoint's manifest: configs, data and phases, steps, stretches, losses and val figures."""
    from tracking_zoo.runs import git_commit

    from .model import count_parameters

    tcfg, recent = run.tcfg, run.history[-50:]
    return {
        "config": {"model": asdict(run.mcfg), "train": asdict(tcfg)},
        "data": {"source": _data_source(tcfg),
                 "sequences": tcfg.sequences or "a new one each time", "phases": run.phases,
                 "format_version": data_format_version(tcfg.data)},
        "git_commit": git_commit(),
        "steps": run.step,
        "wall_time_s": round(run.wall(), 1),
        "stretches": run.stretches,
        "device": run.device,
        "parameters": count_parameters(run.net),
        "final_losses": {k: float(np.mean([h[k] for h in recent])) for k in ("loss", "loss_c", "loss_rt")} if recent else {},
        "val": final_val,
        "lost_threshold": final_val["lost_threshold"],
        "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }
