"""Dataset plugin ``moving_synth``: synthetic sequences of moving objects with ground truth.

Sheet
-----
Scenes
    1 to 6 objects of a split's object set on a table (world z = 0), seen by a
    downward-looking camera (tripod-like or wrist-like, 640x360, fov ~70 deg);
    "identical" splits hold 2 to 4 copies of one object that pass within 2 cm
    of each other.
Motion
    Smooth random SE(3) trajectories (0.05-0.3 m/s, 20-90 deg/s, mostly about
    the vertical, some tilt and lift), collision-checked against each other and
    the table; some objects stay still; the camera moves in some sequences.
Observation
    open3d ray casting, per-object surface texture, Lambertian shading,
    depth-dependent noise, edge dropout and holes; cropped to the workspace and
    sampled to ``num_points``.
Ground truth
    Object poses, per-point object ids, 10 reference grasps chosen in frame 0,
    their contact points and presence (from the noise-free render).
Training stream
    ``training_sequence``: sequences generated on the fly from a training object set
    (``train``, never a benchmark split's), the same generator without references.

Heavy code lives in submodules imported lazily by the methods.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import tracking_zoo as tz
from tracking_zoo.interfaces import TrainingSequence, TrainingStream


@dataclass
class SplitConfig:
    """One split: where its objects come from, how many sequences and frames, which scene type."""

    objects: str = "seen"  # "seen" | "similar" | "novel" or a folder of meshes
    sequences: int = 20
    frames: int = 40
    scene_type: str = "mixed"  # "mixed": 1-6 different objects; "identical": 2-4 copies of one; "crossing": 2 copies
    min_objects: int = 1
    max_objects: int = 6
    # stress axes (docs/stress.md); at these defaults a split's data is what it was without them
    speed_scale: float = 1.0  # multiplies the objects' linear and rotational speeds
    fps: float = 0.0  # camera rate in frames per second (time between frames = 1 / fps); 0: the dataset's fps
    occlusion_frames: int = 0  # k: the objects holding targets leave the view for k frames and come back
    occlusion_start: int = 0  # first frame of that gap; 0: a third into the sequence
    scenes_from: str = ""  # draw the scenes of this split name (the points of a stress sweep share scenes); "": its own


def default_splits() -> dict[str, SplitConfig]:
    """The splits (docs/definitions.md) with their default sizes."""
    return {
        "quickstart": SplitConfig(objects="seen", sequences=3, frames=12, min_objects=3, max_objects=5),
        "val": SplitConfig(objects="seen", sequences=10, frames=40),
        "seen": SplitConfig(objects="seen", sequences=20, frames=40),
        "similar": SplitConfig(objects="similar", sequences=20, frames=40),
        "novel": SplitConfig(objects="novel", sequences=20, frames=40),
        "identical": SplitConfig(objects="seen", sequences=20, frames=40, scene_type="identical", min_objects=2, max_objects=4),
    }


@dataclass
class Config:
    """Generation settings of ``moving_synth`` (all lengths in m, angles in deg as named)."""

    seed: int = 0
    width: int = 640
    height: int = 360
    fov_deg: float = 70.0  # horizontal field of view
    fps: float = 10.0
    num_points: int = 20000
    num_references: int = 10
    reference_max_mu: float = 0.4
    # motion
    min_speed: float = 0.05  # m/s
    max_speed: float = 0.3
    min_rot_speed_deg: float = 20.0  # deg/s about the vertical
    max_rot_speed_deg: float = 90.0
    max_tilt_deg: float = 12.0
    lift_prob: float = 0.3  # share of moving objects that are lifted off the table at times
    still_prob: float = 0.2  # chance that an object of a scene with 2+ objects stays still
    min_moving_share: float = 0.7  # of the reference grasps
    camera_motion_prob: float = 0.4  # chance that the camera drifts during a sequence
    max_camera_speed: float = 0.08  # m/s
    # sensor
    depth_noise: bool = True
    edge_dropout: float = 0.6  # chance of losing a pixel on a depth edge
    holes_per_frame: float = 3.0  # mean number of hole blobs
    # workspace crop (world frame, table top at z = 0): |x|, |y| <= workspace_xy, -0.01 <= z <= workspace_z
    workspace_xy: float = 0.32
    workspace_z: float = 0.35
    # dense labels used to choose the references (tracking_zoo.objects.AnnotationSettings)
    annotation_points: int = 300
    annotation_views: int = 300
    splits: dict[str, SplitConfig] = field(default_factory=default_splits)


class MovingSynthDataset(tz.Dataset):
    """The synthetic moving-object benchmark; see the module docstring for what a sequence holds."""

    name = "moving_synth"
    Config = Config

    def splits(self) -> list[str]:
        """Names of the configured splits."""
        return list(self.cfg.splits)

    def prepare(self, split: str, progress: bool = True) -> Path:
        """Find the cached split or generate it (atomically); return its folder."""
        from .generate import prepare_split

        return prepare_split(self.cfg, split, progress=progress)

    def sequences(self, split: str) -> list[tz.Sequence]:
        """The split's sequences (prepared if needed), lazily loaded, in a fixed order."""
        from .storage import open_split

        return open_split(self.prepare(split, progress=True), split)

    def training_sequence(self, stream: TrainingStream, index: int) -> TrainingSequence:
        """Sequence ``index`` of ``stream``, generated from its object set as a split's sequence is,
        without references; the same stream and index give the same sequence."""
        from .training import training_sequence

        return training_sequence(self.cfg, stream, index)

    def training_key(self, stream: TrainingStream) -> dict:
        """The generator's revision and the stream's generation settings."""
        from .training import training_key

        return training_key(self.cfg, stream)


@tz.hookimpl
def register_datasets(register) -> None:
    register(MovingSynthDataset)
