"""Config dataclasses of the gnn tracker and its training (light: no torch).

All field types are OmegaConf-compatible, and the defaults are what ships:
``TrackerConfig()`` is the tracker ``tz_gnn/defaults.yaml`` builds (a test
holds them equal). ``ModelConfig`` fixes the architecture; a checkpoint stores
it and loading refuses a different one. The paper's sizes are a preset,
``configs/tracker/gnn_paper.yaml``.
"""

from __future__ import annotations

import typing
from dataclasses import dataclass, field, fields
from typing import Any, Dict, Literal, Optional

Pipeline = Literal["hybrid", "pick"]
Features = Literal["encoder", "detector"]
MatchTo = Literal["reference", "previous", "follow"]
PickRule = Literal["argmax", "nearest"]
DataSource = Literal["own", "own_antipodal", "moving_synth"]
RefineWith = Literal["memory", "geometry"]


def check_choices(obj: object, section: str) -> None:
    """Raise ConfigError when a ``Literal`` field of dataclass ``obj`` holds a value outside its choices
    (OmegaConf checks them for configs from files; this covers dataclasses built in Python)."""
    from tracking_zoo.errors import ConfigError

    hints = typing.get_type_hints(type(obj))
    for f in fields(obj):
        choices = typing.get_args(hints[f.name]) if typing.get_origin(hints[f.name]) is Literal else ()
        if choices and getattr(obj, f.name) not in choices:
            raise ConfigError(f"{section}.{f.name}={getattr(obj, f.name)!r}: choose one of {', '.join(map(repr, choices))}")


@dataclass
class ModelConfig:
    """Architecture sizes (the CPU-sized model the shipped checkpoint was trained with)."""

    part_dim: int = 64  # C of each of the 4 feature parts (global, seed, geometric, appearance)
    model_dim: int = 128  # attention width
    rounds: int = 2  # N_c: (self, cross) pairs; 2 -> 4 attention layers
    heads: int = 4
    crop_samples: int = 64
    crop_radius: float = 0.05  # m
    crop_hmin: float = -0.02  # m, along the approach axis
    crop_hmax: float = 0.06  # m
    encoder_points: int = 2048  # points fed to the point-cloud encoder
    crop_points: int = 4096  # points the cylinder crops are taken from
    temporal_dim: int = 128
    temporal_layers: int = 2
    temporal_heads: int = 4
    window: int = 4  # L: reference + L-2 memory frames + current
    detector_feature_dim: int = 0  # > 0 builds adapters for Detections.seed_features (tracker.features=detector)
    # The adapters read sign(x) log(1 + |x|) of the detector's features: contact_graspnet's run from
    # below 1 to above 1e5 between frames, which a linear adapter on the raw values cannot learn from.
    detector_feature_log: bool = False


@dataclass
class TrackerConfig:
    """The ``tracker:`` block of an experiment (name: gnn); the defaults are what ships.

    ``pipeline`` picks the runtime once: ``hybrid`` (the default; tz_gnn/hybrid.py) moves each
    target by the motion its context grasps' correspondences vote for and then aligns its
    reference neighbourhood to the cloud by ICP; ``pick`` (the paper's; tz_gnn/pick.py) outputs
    each target's best-matching detection. Both refine with the memory (``refine``).
    """

    pipeline: Pipeline = "hybrid"
    checkpoint: str = "checkpoints/gnn/gnn.pt"  # repo-relative (or absolute); "" = random weights
    device: str = "cpu"  # "cpu", "cuda", "cuda:N" or "auto" (tracking_zoo.devices.resolve_device)
    refine: bool = True  # False: no refinement
    # "memory": the paper's memory-augmented refiner (tz_gnn/refine.py, weights in `checkpoint`) |
    # "geometry": the learned local registration of tz_gnn/geo_refine.py (weights in geo_checkpoint)
    refine_with: RefineWith = "memory"
    geo_checkpoint: str = "checkpoints/gnn_geo_refiner/refiner.pt"
    geo_iterations: int = 1  # refine_with=geometry: corrections per frame, each on a fresh crop (more: worse on val)
    global_features: bool = True
    pose_code: bool = True  # False: grasp features without the 12-d pose code (a checkpoint trained with pose_dropout)
    # where the seed and global feature parts come from: the tracker's own encoder, or the detector's
    # backbone (Detections.seed_features / global_feature; a checkpoint with model.detector_feature_dim)
    features: Features = "encoder"
    context_grasps: int = 256  # reference-frame detections that join the targets as attention context
    drop_from_below: bool = True  # drop detections approaching from below (world z up)
    memory_size: int = 16  # bounded memory pool per target
    camera_compensation: bool = True  # work in the reference camera's frame (uses Frame.camera_pose)
    # -- pipeline=pick -------------------------------------------------------------------------
    lost_threshold: Optional[float] = None  # best score below this -> target lost; None = the checkpoint's (val-chosen)
    # "reference" (official pre-processing) | "previous" (paper 4.2: the previous frame's pick) |
    # "follow": the reference side with the pose code of each target's last output, against the
    # detections near it (follow_* below), as the hybrid places it and the network is trained
    match_to: MatchTo = "reference"
    # "argmax": the best-scoring detection | "nearest": among the detections scoring within
    # pick_margin of the best, the one nearest the target's last output (not in the paper)
    pick: PickRule = "argmax"
    pick_margin: float = 0.1
    # features=detector: a target takes the seed feature of its anchor, the nearest reference detection
    # (position and rotation: core.anchor_indices),
    # so its pick stands for the anchor: the output is the pick moved by the target's pose relative to
    # the anchor (no effect with the encoder's features)
    anchor_offset: bool = True
    max_jump: float = 0.0  # m; > 0 gates candidates around the last tracked position (not in the paper; 0 = off)
    # -- pipeline=hybrid, and pick with match_to=follow ------------------------------------------
    # each target's reference side is matched with its pose code placed at the target's last estimate
    follow_radius: float = 0.15  # m; only detections this near the estimate (doubles, triples, ... while lost; 0 = all)
    follow_context: float = 0.06  # m; only reference context grasps this near the target (0 = all)
    follow_detections: int = 128  # at most this many detections per target, the nearest to its estimate (0 = all)
    transfer_inlier: float = 0.015  # m: a context match agrees with a motion that brings it this close
    transfer_min_inliers: int = 6  # fewer agreeing context matches: no voted motion (the target may be rescued by ICP)
    transfer_output_inliers: int = 0  # fewer (but at least min_inliers): the estimate moves, nothing is output
    transfer_mutual: bool = True  # votes only from mutual best matches (else every context grasp's best detection)
    # ICP (open3d; point-to-point, then point-to-plane) of the target's reference neighbourhood
    # (align_radius, table removed) onto this frame's cloud from the voted motion, correspondences within
    # align_dist m, kept at a fitness of align_min_fitness (tz_gnn/align.py); 0 = no ICP (votes alone)
    align_dist: float = 0.015
    align_radius: float = 0.06  # m
    align_voxel: float = 0.005  # m
    align_min_fitness: float = 0.3
    # > 0: a target without transfer_min_inliers votes is aligned from its last estimate and found
    # when the fit reaches this fitness (0 = off)
    align_rescue: float = 0.7
    # > 0: a target still not found is aligned from each of its this many best-scoring detections
    # (the motion that brings its reference grasp onto one, either gripper flip) and found at the
    # best fit when reacquire_fitness of its points lie within reacquire_check m of the cloud (0 = off).
    # The check is tighter than align_dist: at the ICP's own 1.5 cm a wrong patch fits as well.
    reacquire: int = 0  # 4 in configs/tracker/gnn_graspnet.yaml
    reacquire_fitness: float = 0.9
    reacquire_check: float = 0.005  # m
    # starts only from detections the target's row scores at least this high (None: its best
    # `reacquire`, whatever they score). The scale is the checkpoint's: 0.6 in
    # configs/tracker/gnn_graspnet.yaml, chosen on val with its checkpoint.
    reacquire_min_score: Optional[float] = None
    align_point_to_point: bool = True  # a point-to-point ICP pass first (point-to-plane alone diverges from starts 1-3 cm off)
    # torch's and open3d's threads (0 = their defaults). 1 by default: on a shared 2-core machine two
    # intra-op torch threads contend badly, and open3d's ICP is bit-reproducible only on one thread.
    # This sets both libraries' process-wide values.
    num_threads: int = 1
    model: ModelConfig = field(default_factory=ModelConfig)

    def __post_init__(self) -> None:
        check_choices(self, "tracker")


@dataclass
class TrainConfig:
    """The ``train:`` block of ``configs/train/gnn.yaml``; the defaults are that file's values."""

    out: str = "checkpoints/gnn/gnn.pt"  # where the checkpoint goes (repo-relative or absolute)
    work_dir: str = "runs/train_gnn"  # periodic checkpoints, log, rerun recording
    # "own" (primitives) | "own_antipodal" (library train set + antipodal detector); tz_gnn/synth.py
    # | "moving_synth" (its training stream + antipodal detector; tz_gnn/stream_windows.py)
    data: DataSource = "moving_synth"
    # moving_synth: scale of the stream's augmentation (1 = the paper's ranges). 0 by default: fresh
    # sequences already vary, and augmenting forces a detection per window (3x the data cost on a CPU)
    augment: float = 0.0
    stream_frames: int = 40  # moving_synth: frames per generated sequence (the benchmark's length); gaps reach it
    # moving_synth: the detector whose grasps (and, for tracker.model.detector_feature_dim > 0, seed and
    # global features) make the windows; its outputs are cached per sequence (feature_cache)
    detector: Dict[str, Any] = field(default_factory=lambda: {"name": "antipodal", "num_grasps": 1024})
    feature_cache: bool = True  # keep each unaugmented sequence's detections under $TRACKING_ZOO_DATA/gnn_features
    # moving_synth: > 0 draws every window from a fixed set of this many sequences, each generated and
    # detected once (fill the cache first: python -m tz_gnn.prefill), so a step costs the network alone;
    # 0 = a new sequence every time (cheap detectors)
    sequences: int = 0
    steps: int = 20000
    max_hours: float = 3.0  # stop (and save) after this wall time
    lr: float = 5e-4
    weight_decay: float = 1e-4
    targets: int = 30  # K reference grasps per window (padded by repetition)
    grasps_per_frame: int = 256  # detected grasps per training frame
    tau: float = 0.1
    beta: float = 1.0
    global_dropout: float = 0.25  # share of windows trained without global features (for the ablation)
    pose_dropout: float = 0.0  # share of windows trained without the pose code (for tracker.pose_code=false)
    # > 0: train for the hybrid pipeline: the reference side's pose code is that of its grasps moved with
    # their objects to each later frame and then off by a random error per object of about this size (m, deg)
    follow_noise_t: float = 0.02
    follow_noise_deg: float = 15.0
    # True: train on the network's own rollouts. A window's later frames are consecutive (at any distance
    # from its reference frame); the first is placed as above, each next one where the network's own
    # detached pick in the frame before puts it: the target at its pick, its object's other grasps moved
    # with it (tracker.match_to=follow's placement, and the hybrid's when its estimate is a wrong grasp)
    rollout: bool = False
    refine_after: int = 300  # steps of correspondence only before the refinement loss joins
    # a shipped checkpoint to start from when work_dir holds no last.pt: its weights, steps, wall time
    # and phases (from its manifest) carry over, the optimiser starts afresh ("" = from scratch)
    init: str = ""
    refine_gate: float = 0.05  # m; a pick farther than this from the truth gets no refinement loss
    val_windows: int = 20
    val_every: int = 150
    save_every: int = 200
    log_every: int = 20
    seed: int = 0
    device: str = "auto"
    num_threads: int = 1
    resume: bool = True

    def __post_init__(self) -> None:
        check_choices(self, "train")
