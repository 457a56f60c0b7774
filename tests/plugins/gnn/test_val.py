from pathlib import Path

import numpy as np

from tracking_zoo.config import build, compose
from tracking_zoo.eval.detection_cache import DetectionCache
from tracking_zoo.paths import project_root
from tz_gnn.val import collect


def test_collect_scores_every_present_target_frame_and_shares_tz_runs_detection_cache(data_root):
    """tz_gnn.val reads and fills the detection cache under the key tz run gives the val split (its
    prepared folder's name included), so its detections are tz run's and go stale with the data."""
    cfg = compose(project_root() / "configs/experiment/quickstart.yaml", [
        "splits=[val]", "dataset.splits.val.sequences=1", "dataset.splits.val.frames=3", "dataset.splits.val.max_objects=2",
        "detector.num_grasps=128", "tracker.pipeline=pick", "tracker.pick.lost_threshold=-1e9"])
    scores, correct, absent = collect(cfg, 1)
    assert len(scores) == len(correct) > 0 and np.isfinite(scores).all() and absent >= 0
    dataset = build("dataset", cfg.dataset)
    seq = dataset.sequences("val")[0]
    runner_cache = DetectionCache(cfg.detector, cfg.dataset, "val", data_id=Path(dataset.prepare("val")).name)  # as tz run keys it
    assert runner_cache.load(seq.name, seq.num_frames) is not None
