"""Filling the training feature cache before training: ``python -m tz_gnn.prefill CONFIG [overrides] [--part i/n]``.

With ``train.sequences`` = N the gnn trains on sequences 0 .. N-1 of the moving_synth training
stream, each detected once by ``train.detector`` into ``$TRACKING_ZOO_DATA/gnn_features/``.
Detection is what costs (graspnet: 13-27 s of one core for a 40-frame sequence, its generation included), so it can be done ahead,
in ``n`` processes at once (``--part 0/2`` and ``--part 1/2`` on two cores), each taking every
n-th sequence; the validation sequences (another stream) are filled by the first part. The training
run then reads the same cache (the key is the detector's config and identity and the stream's settings).
"""

from __future__ import annotations

import argparse
import time


def prefill(config, part: int = 0, parts: int = 1) -> int:
    """Detect this part's share of sequences 0 .. train.sequences-1 (and, for part 0, the validation
    windows' sequences) into the feature cache; ``config``: a composed training config. Returns how many
    sequences were detected (cached ones are skipped)."""
    import numpy as np

    from tracking_zoo.config import validate_train_block
    from tracking_zoo.errors import ConfigError

    from .settings import TrainConfig
    from .train import VAL_SEED_OFFSET, tracker_config, window_source

    tcfg: TrainConfig = validate_train_block(config, TrainConfig)
    if tcfg.data != "moving_synth" or tcfg.sequences <= 0:
        raise ConfigError("prefill needs train.data=moving_synth and train.sequences > 0 (the fixed set to detect)")
    if not 0 <= part < parts:
        raise ConfigError(f"--part {part}/{parts}: the part must be in 0 .. {parts - 1}")
    mcfg = tracker_config(config).model
    if tcfg.num_threads:
        import torch

        torch.set_num_threads(tcfg.num_threads)  # one process per core
    done = 0
    if part == 0:  # the validation windows, drawn exactly as train() draws them
        vgen = window_source(tcfg, mcfg, tcfg.seed + VAL_SEED_OFFSET)
        vrng = np.random.default_rng(tcfg.seed + VAL_SEED_OFFSET)
        for _ in range(tcfg.val_windows):
            vgen.window(vrng)
    gen = window_source(tcfg, mcfg, tcfg.seed)
    for index in range(part, tcfg.sequences, parts):
        t = time.time()
        n = gen.fill([index])
        done += n
        print(f"sequence {index}: {'detected' if n else 'cached'} ({time.time() - t:.1f} s)", flush=True)
    return done


def main() -> None:
    ap = argparse.ArgumentParser(description="fill the gnn training feature cache (train.sequences of the stream)")
    ap.add_argument("config", help="training file, e.g. configs/train/gnn_graspnet.yaml")
    ap.add_argument("--part", default="0/1", help="i/n: this process takes sequences i, i+n, i+2n, ...")
    ap.add_argument("overrides", nargs="*")
    args = ap.parse_args()
    from tracking_zoo.config import compose

    try:
        i, n = (int(v) for v in args.part.split("/"))
    except ValueError:
        ap.error(f"--part {args.part}: expected i/n, e.g. 0/2")
    print(f"{prefill(compose(args.config, args.overrides), i, n)} sequences detected")


if __name__ == "__main__":
    main()
