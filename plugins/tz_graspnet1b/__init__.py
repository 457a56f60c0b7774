"""Dataset plugin ``graspnet1b``: reads GraspNet-1Billion's on-disk layout.

Sheet
-----
Layout read
    ``scenes/scene_XXXX/{kinect,realsense}/{rgb,depth,label}/NNNN.png``, ``meta/NNNN.mat``
    (``poses`` (3, 4, n), ``cls_indexes`` (1, n), ``intrinsic_matrix``, ``factor_depth``),
    ``annotations/NNNN.xml``, ``camK.npy``, ``camera_poses.npy`` (256, 4, 4; fewer do when they reach the last view read),
    ``cam0_wrt_table.npy``; ``models/XXX/`` meshes; ``grasp_label/XXX_labels.npz``
    (``points``, ``offsets`` = angle, depth, width, ``scores`` = friction coefficient);
    ``collision_label/scene_XXXX/collision_labels.npz`` (``arr_i`` per object, in the order of
    ``scenes/scene_XXXX/object_id_list.txt`` when present, else of the first view's ``cls_indexes``).
Sequences
    ``layout: published`` (the default, as the published results are scored): 17 sequences per scene
    and camera, views ``1 + 15k`` to ``7 + 15k`` for k = 0..16 (``sequences_per_scene`` caps k);
    ``layout: scenes``: one sequence per scene, ``frames`` views (every ``stride``-th, from ``start``).
    Scenes 100-129 are ``seen``, 130-159 ``similar``, 160-189 ``novel``. A partial copy gives the
    scenes present, with one DataWarning naming those missing.
Ground truth
    Object ids are the label index, GraspNet's 0-based model id + 1 (``cls_indexes``, the label
    images' values), in the truths and in every 17-column row. Object poses from the meta files,
    per-point ids from the label images, 10 reference grasps
    chosen in the first view from the dense labels and their presence per view (docs/definitions.md's
    rule, applied to the recorded depth since no noise-free render exists).
    ``references: published`` (the default): the published recipe as far as labels stand in for
    the detector: feasible (0 < mu <= 1.2) collision-free label grasps within 1 cm of the observed
    cloud, NMS (3 cm, 30 deg), the 50 best, of those the 10 with the largest mu (the published
    descending sort), the best repeated when fewer remain. ``references: labels``: mu <= 0.4,
    present, 3 cm apart, spread over the objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import tracking_zoo as tz


def default_scene_ranges() -> dict[str, list[int]]:
    """GraspNet-1Billion's test splits: first and last scene id (inclusive)."""
    return {"seen": [100, 129], "similar": [130, 159], "novel": [160, 189]}


@dataclass
class Config:
    """Where the data is and how sequences are cut from it."""

    root: str = "~/data/graspnet"
    camera: str = "realsense"  # "realsense" | "kinect"
    start: int = 0  # first view of each sequence
    stride: int = 1  # view step
    frames: int = 40  # views per sequence
    num_points: int = 20000
    num_references: int = 10
    reference_max_mu: float = 0.4
    max_candidates_per_object: int = 20000
    seed: int = 0
    layout: str = "published"  # "published": 7-view sequences 1+15k..7+15k; "scenes": one per scene (start, stride, frames)
    sequences_per_scene: int = 17  # published layout: k = 0..sequences_per_scene-1
    references: str = "published"  # "published" recipe or "labels" (see the module docstring)
    splits: dict[str, list[int]] = field(default_factory=default_scene_ranges)


class GraspNet1BDataset(tz.Dataset):
    """GraspNet-1Billion as sequences of consecutive camera views (see the module docstring)."""

    name = "graspnet1b"
    Config = Config
    # In memory a row's object id is the label index (model id + 1, 0 the table); exports carry
    # graspnetAPI's 0-based model id, as its loadGrasp writes it.
    exported_object_id_offset = 1

    def splits(self) -> list[str]:
        """Configured split names."""
        return list(self.cfg.splits)

    def prepare(self, split: str, progress: bool = True) -> Path:
        """Check that the split's scenes exist; return the data root."""
        from .reader import check_split

        return check_split(self.cfg, split)

    def sequences(self, split: str) -> list[tz.Sequence]:
        """The split's sequences in scene (then first-view) order."""
        from .reader import split_sequences

        return split_sequences(self.cfg, split)


@tz.hookimpl
def register_datasets(register) -> None:
    register(GraspNet1BDataset)
