"""The dataset's training stream: sequences generated on the fly from a training object set.

A training sequence is generated exactly as a benchmark split's (the same generator and
settings), with no reference grasps, from a split named after the stream that holds one sequence
per index: ``stream.name`` and ``stream.seed`` pick the scenes, ``stream.objects`` the object
set, ``stream.frames`` the length.
"""

from __future__ import annotations

import copy
import dataclasses
from functools import lru_cache

import numpy as np

from tracking_zoo.interfaces import TrainingSequence, TrainingStream, TrainingTruth

from . import Config, SplitConfig
from .storage import POINT_SCALE


def stream_config(cfg: Config, stream: TrainingStream) -> Config:
    """``cfg`` with ``stream.seed`` and one split, ``stream.name``, of ``stream.frames`` frames of ``stream.objects``."""
    out = copy.deepcopy(cfg)
    out.seed = int(stream.seed)
    out.splits = {stream.name: SplitConfig(objects=stream.objects, sequences=1, frames=int(stream.frames))}
    return out


def training_key(cfg: Config, stream: TrainingStream) -> dict:
    """The generator's revision and the stream's full configuration (see :meth:`Dataset.training_key`)."""
    from .generate import GENERATOR_REVISION

    return {"generator": GENERATOR_REVISION, "config": dataclasses.asdict(stream_config(cfg, stream))}


@lru_cache(maxsize=4)
def _models(objects: str) -> tuple:
    """The object set's models (loaded once per process)."""
    from .objects_io import models_by_name

    return tuple(models_by_name(objects).values())


def training_sequence(cfg: Config, stream: TrainingStream, index: int) -> TrainingSequence:
    """Sequence ``index`` of ``stream``, generated now (see :meth:`Dataset.training_sequence`)."""
    from .generate import generate_sequence

    arrays, entry = generate_sequence(stream_config(cfg, stream), stream.name, int(index), list(_models(stream.objects)),
                                      with_references=False)
    truth = TrainingTruth(object_ids=arrays["object_ids"], object_names=list(entry["object_names"]),
                          object_poses=arrays["object_poses"], point_object_ids=arrays["point_object_ids"])
    W, H = (int(v) for v in arrays["image_size"])
    return TrainingSequence(index=int(index), points=arrays["points"].astype(np.float64) * POINT_SCALE, colors=arrays["colors"],
                            timestamps=arrays["timestamps"], camera_poses=arrays["camera_poses"],
                            intrinsics=arrays["intrinsics"], image_size=(W, H), truth=truth)
