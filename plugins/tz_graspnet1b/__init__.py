"""Dataset plugin ``graspnet1b``: reads GraspNet-1Billion's on-disk layout.

Sheet
-----
Layout read
    ``scenes/scene_XXXX/{kinect,realsense}/{rgb,depth,label}/NNNN.png``, ``meta/NNNN.mat``
    (``poses`` (3, 4, n), ``cls_indexes`` (1, n), ``intrinsic_matrix``, ``factor_depth``),
    ``annotations/NNNN.xml``, ``camK.npy``, ``camera_poses.npy`` (256, 4, 4),
    ``cam0_wrt_table.npy``; ``models/XXX/`` meshes; ``grasp_label/XXX_labels.npz``
    (``points``, ``offsets`` = angle, depth, width, ``scores`` = friction coefficient);
    ``collision_label/scene_XXXX/collision_labels.npz`` (``arr_i`` per object, in the order of
    ``scenes/scene_XXXX/object_id_list.txt`` when present, else of the first view's ``cls_indexes``).
Sequences
    ``frames`` consecutive views (every ``stride``-th, from ``start``) of one scene and camera;
    scenes 100-129 are ``seen``, 130-159 ``similar``, 160-189 ``novel``.
Ground truth
    Object poses from the meta files, per-point ids from the label images, 10 reference grasps
    chosen in the first view from the dense labels (mu <= 0.4, collision-free, near the observed
    cloud, present, 3 cm apart, spread over objects) and their presence per view (the contract's
    rule, applied to the recorded depth since no noise-free render exists).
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
    splits: dict[str, list[int]] = field(default_factory=default_scene_ranges)


class GraspNet1BDataset(tz.Dataset):
    """GraspNet-1Billion as sequences of consecutive camera views (see the module docstring)."""

    name = "graspnet1b"
    Config = Config

    def splits(self) -> list[str]:
        """Configured split names."""
        return list(self.cfg.splits)

    def prepare(self, split: str, progress: bool = True) -> Path:
        """Check that the split's scenes exist; return the data root."""
        from .reader import check_split

        return check_split(self.cfg, split)

    def sequences(self, split: str) -> list[tz.Sequence]:
        """One sequence per scene of the split, in scene order."""
        from .reader import split_sequences

        return split_sequences(self.cfg, split)


@tz.hookimpl
def register_datasets(register) -> None:
    register(GraspNet1BDataset)
