"""The gnn tracker's outputs on a small rendered window, for the golden-output test (test_golden_outputs.py).

``record(window, tiny, folder)`` runs every variant of ``VARIANTS`` (both pipelines, refinement off, the
memory refiner and the geometric one, the pick's three placements, the hybrid's re-acquisition) through the
public tracker interface: random tiny weights (seeded; the memory refiner's heads perturbed so that
refinement moves the outputs) and the shipped geometric refiner. ``golden_outputs.npz`` beside this file
holds what the tracker gave before its options were nested and its refinement became one strategy object;
after a change that is meant to alter the outputs, rewrite it with
``python -m gnn.golden`` (from tests/plugins) and say why in the commit.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).with_name("golden_outputs.npz")
NEVER_LOST = {"pipeline": "pick", "pick.lost_threshold": -1e9}
VARIANTS: dict[str, dict] = {
    "hybrid_off": {"refine": False},
    "hybrid_memory": {},
    "hybrid_geometry": {"refiner.kind": "geometry"},
    "hybrid_reacquire": {"refine": False, "hybrid.votes.min_inliers": 10**6, "hybrid.reacquire.detections": 4},
    "pick_off": {"refine": False, **NEVER_LOST},
    "pick_memory": {**NEVER_LOST},
    "pick_geometry": {"refiner.kind": "geometry", **NEVER_LOST},
    "pick_follow_geometry": {"refiner.kind": "geometry", "pick.match_to": "follow", **NEVER_LOST},
    "pick_previous": {"pick.match_to": "previous", **NEVER_LOST},
}


def tiny_weights(tiny, folder: Path) -> str:
    """A checkpoint of the tiny architecture with seeded random weights, its refiner's heads not the identity."""
    import torch

    from tz_gnn.checkpoint import save_checkpoint
    from tz_gnn.model import GnnNet

    torch.manual_seed(0)
    net = GnnNet(tiny)
    for head in (net.refiner.to_rot, net.refiner.to_t):
        torch.nn.init.normal_(head[-1].weight, std=0.1)
    path = folder / "golden" / "gnn.pt"
    path.parent.mkdir(parents=True, exist_ok=True)
    save_checkpoint(path, {"state_dict": net.state_dict(), "arch": asdict(tiny)}, {"lost_threshold": -5.0})
    return str(path)


def record(window, tiny, folder: Path) -> dict[str, np.ndarray]:
    """{"<variant>/<update>/<poses|ids|scores>": array} of every variant over the window's frames, twice
    over (more updates than the tiny memory holds)."""
    from tz_gnn import GnnTracker, TrackerConfig

    from .conftest import as_frames

    frames, dets = as_frames(window)
    targets = dets[0].grasps[np.arange(5)].with_columns(track_ids=np.arange(10, 15))
    base = TrackerConfig(checkpoint=tiny_weights(tiny, folder), model=tiny, num_threads=1)
    out = {}
    for name, options in VARIANTS.items():
        trk = GnnTracker(base.with_options({"refiner.memory_size": 2, **options}))
        trk.reset(frames[0], dets[0], targets)
        for u, (f, d) in enumerate(list(zip(frames[1:], dets[1:])) * 2):
            o = trk.update(f, d)
            out[f"{name}/{u}/poses"], out[f"{name}/{u}/ids"], out[f"{name}/{u}/scores"] = o.poses, o.track_ids, o.scores
    return out


if __name__ == "__main__":
    import tempfile

    from .conftest import tiny_model, window_of

    with tempfile.TemporaryDirectory() as tmp:
        np.savez_compressed(GOLDEN, **record(window_of(), tiny_model(), Path(tmp)))
    print(GOLDEN)
