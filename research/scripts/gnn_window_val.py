"""The gnn network's correspondence figures of several checkpoints on the same validation windows.

    python research/scripts/gnn_window_val.py CHECKPOINT [CHECKPOINT ...] [--config configs/train/gnn_graspnet.yaml]
                                        [--windows 40] [--markdown] [--set train.follow_noise_t=0 ...]

The windows are those a training run validates on (the training config's val stream of
moving_synth training objects, its detector's grasps; read from the feature cache). Each checkpoint
is scored with its own architecture from its manifest, so one trained on the encoder's features and
one on the detector's frozen features meet the same frames, grasps and targets. Printed per
checkpoint: top-1 within the gate (the share of target-frames whose best-scoring detection is the
same grasp, 3 cm / 30 deg, of those where one exists), the MGTA-like proxy at the best lost
threshold, and the picks' and refined errors (cm, deg) on the correct picks. ``--set`` overrides the
training config, e.g. ``train.follow_noise_t=0 train.follow_noise_deg=0`` places the reference side at
its reference poses, as the pick pipeline does. The truth is read here
only to label windows and score picks, as in training.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

COLUMNS = ("top1_within_gate", "mgta_proxy", "pick_t_mean", "pick_r_mean", "ref_t_mean", "ref_r_mean")


def score(checkpoints: list[str], config: str, windows: int, overrides: list[str] | None = None) -> list[dict]:
    """One dict per checkpoint: its path, its feature source and :func:`tz_gnn.train.evaluate`'s figures."""
    import torch
    from omegaconf import OmegaConf

    from tracking_zoo.config import compose, validate_train_block
    from tracking_zoo.paths import resolve_path
    from tz_gnn.checkpoint import load_checkpoint
    from tz_gnn.model import GnnNet
    from tz_gnn.settings import ModelConfig, TrainConfig
    from tz_gnn.train import VAL_SEED_OFFSET, evaluate, make_batch, window_source

    torch.set_num_threads(1)
    tcfg = validate_train_block(compose(config, overrides), TrainConfig)
    seed = tcfg.seed + VAL_SEED_OFFSET  # the stream train() validates on
    nets = []
    for path in checkpoints:
        payload, manifest = load_checkpoint(resolve_path(path))
        mcfg = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(ModelConfig), manifest["config"]["model"]))
        net = GnnNet(mcfg)
        net.load_state_dict(payload["state_dict"])
        nets.append((path, mcfg, net))
    gen, rng = window_source(tcfg, nets[0][1], seed), np.random.default_rng(seed)
    frames = []
    while len(frames) < windows:
        w = gen.window(rng)
        if (w[0].grasp_obj > 0).any():  # make_batch needs a target on an object
            frames.append(w)
    out = []
    for path, mcfg, net in nets:
        brng = np.random.default_rng(seed)  # the same targets for every checkpoint
        batches = [make_batch(w, mcfg, tcfg, brng) for w in frames]
        res = evaluate(net, batches, tcfg)
        out.append({"checkpoint": path, "features": "detector" if mcfg.detector_feature_dim else "encoder", **res})
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoints", nargs="+")
    ap.add_argument("--config", default="configs/train/gnn_graspnet.yaml", help="the training config whose val windows are used")
    ap.add_argument("--windows", type=int, default=40)
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE", help="overrides of the training config")
    args = ap.parse_args()
    rows = score(args.checkpoints, args.config, args.windows, args.set)
    if not args.markdown:
        print(json.dumps(rows, indent=2))
        return 0
    print("| checkpoint | features | top-1 within gate | MGTA proxy | pick cm | pick deg | refined cm | refined deg |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| `{r['checkpoint']}` | {r['features']} | " + " | ".join(f"{r.get(c, float('nan')):.3f}" if c in COLUMNS[:2]
                                                                       else f"{r.get(c, float('nan')):.2f}" for c in COLUMNS) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
