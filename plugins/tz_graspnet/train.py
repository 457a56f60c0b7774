"""Training loop: Adam on graspnet's loss over the cached moving_synth training set.

Resumable: ``<out>/last.pt`` (weights, optimiser, step, elapsed time, history)
is written every ``save_every`` steps and on SIGINT/SIGTERM or a ``<out>/STOP``
file; a new run continues from it. Every ``val_every`` steps the val AP (label
lookup proxy, :mod:`.val`) is measured; the best weights go to
``<out>/graspnet.pt`` with ``manifest.json``. Training stops at ``max_steps``,
after ``max_hours`` of training time in total, or when val AP has not improved
for ``patience`` validations. Losses go to the console and to a rerun recording.
"""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from tracking_zoo.config import validate_train_block
from tracking_zoo.devices import resolve_device
from tracking_zoo.paths import resolve_path
from tracking_zoo.progress import status
from tracking_zoo.runs import git_commit

from . import Config, TrainConfig
from . import checkpoint as ckpt_io
from .data import DATA_FORMAT_VERSION, TrainingSet, build_training_set, data_folder, describe
from .detector import GraspNetRuntime
from .loss import graspnet_loss
from .model import GraspNet, count_parameters
from .val import average_precision, label_mu, precision_table

SHIPPED = "graspnet.pt"
LAST = "last.pt"


_INFOS: dict[str, object] = {}


def _object_info(objects: str, name: str):
    """ObjectInfo of a named object of an object set (loaded once)."""
    if not _INFOS:
        from tracking_zoo.objects.library import load_object_set

        _INFOS.update({m.name: m.info() for m in load_object_set(objects)})
    return _INFOS[name]


def validate(net: GraspNet, data: TrainingSet, tc: TrainConfig, device: torch.device, max_frames: int = 40) -> dict:
    """Val AP of ``net`` on up to ``max_frames`` val frames, through the detector's own pipeline.

    Grasps are judged on the meshes by the project's detector evaluation
    (:func:`tracking_zoo.objects.detector_eval.frame_precision`: NMS, top 10 per object,
    contacts, antipodal test, collisions); without it, by the label lookup of :mod:`.val`.
    """
    try:
        from tracking_zoo.objects.detector_eval import frame_precision
    except ImportError:
        frame_precision = None
    frames = data.frames("val")[:max_frames]
    if not frames:
        return {"ap": float("nan"), "ap_mu04": float("nan"), "ap_mu08": float("nan"), "frames": 0}
    was_training = net.training
    net.eval()
    seeds = net.cfg.sa_npoints[1]
    cfg = Config(num_grasps=seeds, device=str(device), num_points=tc.num_points, sa1_npoint=net.cfg.sa_npoints[0])
    runtime = GraspNetRuntime(cfg, net=net)
    tables = []
    rng = np.random.default_rng(12345)
    for path, j in frames:
        _, _, info = data.sample(path, j, rng)
        grasps, _, _ = runtime.detect_points(info["full_points"])
        grasps = grasps[grasps.scores > -1]
        ids = [int(i) for i in info["object_ids"]]
        if frame_precision is not None:
            objects = {i: _object_info(tc.objects, n) for i, n in zip(ids, info["object_names"])}
            poses = {i: p for i, p in zip(ids, info["object_poses"])}
            tables.append(frame_precision(grasps, objects, poses, info["camera_pose"]))
        else:
            grasps = grasps.nms()[:50]
            mus = label_mu(grasps, [data.table(n) for n in info["object_names"]], list(info["object_poses"]), info["camera_pose"])
            tables.append(precision_table(mus))
    net.train(was_training)
    out = average_precision(tables)
    out["frames"] = len(frames)
    out["method"] = "meshes (tracking_zoo.objects.detector_eval)" if frame_precision is not None else "label lookup proxy"
    return out


def _val_set(data: TrainingSet, max_frames: int) -> list[str]:
    """The val frames a validation uses, as 'scene:frame' names (to notice a changed val set on resume)."""
    return [f"{p.stem}:{j}" for p, j in data.frames("val")[:max_frames]]


def rebaseline(state: dict, shipped: Path, data: TrainingSet, tc: TrainConfig, device: torch.device,
                val_set: list[str]) -> None:
    """The val set changed since the best AP was measured: measure the shipped weights (the
    checkpoint ``shipped``) on the new one, ``val_set`` ('scene:frame' names), so that later
    validations are compared with the same frames (and patience starts again); updates ``state``."""
    blob, _, _ = ckpt_io.load(shipped, expected=tc.net)
    best = GraspNet(tc.net).to(device)
    ckpt_io.load_into(best, blob, str(shipped))
    v = validate(best, data, tc, device, tc.val_frames)
    v.update(step=state["best_step"], rebaselined_at_step=state["step"])
    status(f"val set changed ({len(state.get('val_set') or [])} -> {len(val_set)} frames): shipped weights "
           f"(step {state['best_step']}) re-measured: AP {v['ap']:.4f}")
    state["val"].append(v)
    state["best_ap"], state["bad_vals"] = v["ap"], 0


def _rerun(path: Path):
    try:
        import rerun as rr
    except ImportError:
        return None
    rec = rr.RecordingStream("tz_graspnet_train")
    path.parent.mkdir(parents=True, exist_ok=True)
    rec.save(str(path))
    return rec


class TrainingRun:
    """One (possibly resumed) training run: the network, the optimiser and the run's ``state``
    (step, training time, best val AP, histories), saved to ``<out>/last.pt`` and, at each best
    val AP, shipped to ``<out>/graspnet.pt``."""

    def __init__(self, tc: TrainConfig, data: TrainingSet, folder: Path, out: Path, device: torch.device) -> None:
        self.tc, self.data, self.folder, self.out, self.device = tc, data, folder, out, device
        self.train_frames = data.frames("train")
        torch.manual_seed(tc.seed)
        self.net = GraspNet(tc.net).to(device)
        self.opt = torch.optim.Adam(self.net.parameters(), lr=tc.lr)
        self.state = {"step": 0, "elapsed_s": 0.0, "best_ap": -1.0, "best_step": -1, "bad_vals": 0, "history": [], "val": []}
        self.last = out / LAST
        self.resume()
        status(f"graspnet: {count_parameters(self.net)} parameters, {len(self.train_frames)} training frames, device {device}")
        self.rec = _rerun(folder / "logs" / f"train-{time.strftime('%Y%m%d-%H%M%S')}.rrd") if tc.rerun else None
        self.train_cfg_dict = OmegaConf.to_container(OmegaConf.structured(tc))

    def resume(self) -> None:
        """Continue from ``last.pt`` when there is one; re-measure the shipped weights when the val set changed."""
        tc, state = self.tc, self.state
        if self.last.exists():
            blob, _, _ = ckpt_io.load(self.last, expected=tc.net)
            ckpt_io.load_into(self.net, blob, str(self.last))
            self.opt.load_state_dict(blob["optimizer"])
            state.update(blob["train_state"])
            status(f"resuming from {self.last} at step {state['step']}")
        val_set = _val_set(self.data, tc.val_frames)
        if state.get("val_set") != val_set and (self.out / SHIPPED).exists() and state["best_step"] >= 0:
            rebaseline(state, self.out / SHIPPED, self.data, tc, self.device, val_set)
        state["val_set"] = val_set

    def manifest(self, extra: dict) -> dict:
        """A checkpoint's manifest: the training config, data, commit, device, progress and ``extra``."""
        state = self.state
        return {
            "plugin": "graspnet", "training_config": self.train_cfg_dict, "data_format_version": DATA_FORMAT_VERSION,
            "data": describe(self.folder), "git_commit": git_commit(), "device": str(self.device),
            "steps": state["step"], "wall_time_s": round(state["elapsed_s"], 1),
            "final_losses": state["history"][-1] if state["history"] else {}, **extra,
        }

    def save_last(self) -> None:
        """Write the resume state ``last.pt`` (weights, optimiser, run state)."""
        ckpt_io.save(self.last, self.net.state_dict(), self.tc.net, self.manifest({"kind": "resume state"}),
                     extra={"optimizer": self.opt.state_dict(), "train_state": self.state})

    def limit_reached(self) -> str | None:
        """Why training stops now (``max_steps``, ``max_hours``, a STOP file), or None."""
        tc, state = self.tc, self.state
        if state["step"] >= tc.max_steps:
            return f"max_steps {tc.max_steps}"
        if state["elapsed_s"] >= tc.max_hours * 3600:
            return f"max_hours {tc.max_hours}"
        if (self.out / "STOP").exists():
            return "STOP file"
        return None

    def step(self, rng: np.random.Generator) -> tuple[dict, float]:
        """One optimiser step on a batch drawn with ``rng`` at the step's learning rate; returns
        (the loss parts, the learning rate)."""
        tc, data = self.tc, self.data
        lr = tc.lr * 0.1 ** sum(self.state["step"] >= s for s in tc.lr_decay_steps)
        for g in self.opt.param_groups:
            g["lr"] = lr
        picks = [self.train_frames[i] for i in rng.choice(len(self.train_frames), tc.batch_size)]
        samples = [data.sample(p, j, rng) for p, j in picks]
        xyz = torch.from_numpy(np.stack([s[0] for s in samples])).to(self.device)
        end = self.net(xyz, labels=[s[1] for s in samples])
        loss, parts = graspnet_loss(end)
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        return parts, lr

    def log(self, prefix: str, values: dict) -> None:
        """Scalars ``<prefix>/<key>`` to the rerun recording (when there is one) at the current step."""
        if self.rec is None:
            return
        import rerun as rr

        if prefix == "train":
            self.rec.set_time("step", sequence=self.state["step"])
        for k, v in values.items():
            self.rec.log(f"{prefix}/{k}", rr.Scalars(v))

    def report(self, window: list[dict], lr: float) -> None:
        """The mean of the last steps' loss parts into the history and the console."""
        state = self.state
        mean = {k: float(np.mean([w[k] for w in window])) for k in window[0]}
        state["history"].append({"step": state["step"], **{k: round(v, 5) for k, v in mean.items()}})
        status(f"step {state['step']}  loss {mean['loss']:.4f}  obj {mean['objectness']:.3f} (acc {mean['objectness_acc']:.2f})"
               f"  view {mean['view']:.3f}  score {mean['score']:.3f}  angle {mean['angle']:.3f}"
               f"  width {mean['width']:.3f}  tol {mean['tolerance']:.3f}  lr {lr:.0e}  {state['elapsed_s'] / 60:.1f} min")

    def validate_and_ship(self) -> str | None:
        """Measure val AP; ship the weights when it is the best so far. Returns why training stops
        (no improvement for ``patience`` validations) or None."""
        tc, state = self.tc, self.state
        v = validate(self.net, self.data, tc, self.device, tc.val_frames)
        v["step"] = state["step"]
        state["val"].append(v)
        status(f"val at step {state['step']}: AP {v['ap']:.4f}  AP0.4 {v['ap_mu04']:.4f}  AP0.8 {v['ap_mu08']:.4f} ({v['frames']} frames)")
        self.log("val", {k: v[k] for k in ("ap", "ap_mu04", "ap_mu08")})
        if v["ap"] > state["best_ap"]:
            state["best_ap"], state["best_step"], state["bad_vals"] = v["ap"], state["step"], 0
            ckpt_io.save(self.out / SHIPPED, self.net.state_dict(), tc.net, self.manifest({"val": v}), shared_manifest=True)
            return None
        state["bad_vals"] += 1
        return f"val AP did not improve for {tc.patience} validations" if state["bad_vals"] >= tc.patience else None

    def loop(self, stop: dict) -> None:
        """Train until a limit, a validation or ``stop["reason"]`` (set by a signal) stops it."""
        tc, state = self.tc, self.state
        rng = np.random.default_rng([tc.seed, state["step"]])
        self.net.train()
        t_mark = time.time()
        window: list[dict] = []
        while stop["reason"] is None:
            reason = self.limit_reached()
            if reason is not None:
                stop["reason"] = reason
                break
            parts, lr = self.step(rng)
            now = time.time()
            state["elapsed_s"] += now - t_mark
            t_mark = now
            state["step"] += 1
            parts["lr"] = lr
            window.append(parts)
            self.log("train", parts)
            if state["step"] % 10 == 0:
                self.report(window, lr)
                window = []
            if state["step"] % tc.save_every == 0:
                self.save_last()
            if state["step"] % tc.val_every == 0:
                stop["reason"] = self.validate_and_ship() or stop["reason"]
                t_mark = time.time()  # validation time is not training time

    def ship(self, reason: str | None) -> Path:
        """The shipped checkpoint with the whole run's outcome in its manifest (the current weights
        when no validation ran yet, saying so)."""
        shipped = self.out / SHIPPED
        if not shipped.exists():
            ckpt_io.save(shipped, self.net.state_dict(), self.tc.net, self.manifest({"val": None}), shared_manifest=True)
        _finish_manifest(shipped, self.state, reason)
        return shipped


def train(config: DictConfig) -> Path:
    """Run (or resume) training from a composed config with a ``train`` block; returns the shipped checkpoint path."""
    tc: TrainConfig = validate_train_block(config, TrainConfig)
    torch.set_num_threads(max(1, tc.threads))
    device = resolve_device(tc.device, "train.device")
    out = resolve_path(tc.out)
    out.mkdir(parents=True, exist_ok=True)
    folder = data_folder(tc.data)
    if not (folder / "manifest.json").exists():
        status(f"building the graspnet training set in {folder} (resumable)")
        build_training_set(folder, tc.train_scenes, tc.val_scenes, tc.objects, tc.frames_per_scene, seed=tc.seed)
    run = TrainingRun(tc, TrainingSet(folder, tc.num_points), folder, out, device)
    stop: dict = {"reason": None}

    def _handler(signum, _frame):
        stop["reason"] = f"signal {signum}"

    old = {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        run.loop(stop)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        run.save_last()
    state = run.state
    status(f"training stopped: {stop['reason']} at step {state['step']} ({state['elapsed_s'] / 3600:.2f} h)")
    return run.ship(stop["reason"])


def _finish_manifest(shipped: Path, state: dict, reason: str | None) -> None:
    """Add the whole run's outcome to the shipped checkpoint's manifest (the sha256 stays the file's)."""
    mpath = shipped.parent / "manifest.json"
    m = json.loads(mpath.read_text())
    m["training_run"] = {
        "total_steps": state["step"], "total_wall_time_s": round(state["elapsed_s"], 1), "stop_reason": reason,
        "best_val_step": state["best_step"], "best_val_ap": state["best_ap"], "val_history": state["val"],
        "loss_history_tail": state["history"][-20:],
    }
    tmp = mpath.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(m, indent=2) + "\n")
    tmp.replace(mpath)


