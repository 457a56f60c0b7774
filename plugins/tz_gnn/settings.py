"""Config dataclasses of the gnn tracker and its training (light: no torch).

All field types are OmegaConf-compatible, and the defaults are what ships:
``TrackerConfig()`` is the tracker ``tz_gnn/defaults.yaml`` builds (a test
holds them equal). ``ModelConfig`` fixes the architecture; a checkpoint stores
it and loading refuses a different one. The paper's sizes are a preset,
``configs/tracker/gnn_paper.yaml``.
"""

from __future__ import annotations

import typing
from dataclasses import dataclass, field, fields, is_dataclass
from typing import Any, ClassVar, Dict, Literal, Optional

Pipeline = Literal["hybrid", "pick"]
Features = Literal["encoder", "detector"]
MatchTo = Literal["reference", "previous", "follow"]
DataSource = Literal["own", "own_antipodal", "moving_synth"]
RefinerKind = Literal["memory", "geometry"]
Place = Literal["output", "hybrid"]


def check_choices(obj: object, section: str) -> None:
    """Raise ConfigError when a ``Literal`` field of dataclass ``obj`` (or of a dataclass inside it) holds a
    value outside its choices (OmegaConf checks them for configs from files; this covers dataclasses
    built in Python). ``section`` is the key path of ``obj`` in error messages (``tracker``)."""
    from tracking_zoo.errors import ConfigError

    hints = typing.get_type_hints(type(obj))
    for f in fields(obj):
        value = getattr(obj, f.name)
        choices = typing.get_args(hints[f.name]) if typing.get_origin(hints[f.name]) is Literal else ()
        if choices and value not in choices:
            raise ConfigError(f"{section}.{f.name}={value!r}: choose one of {', '.join(map(repr, choices))}")
        if is_dataclass(value):
            check_choices(value, f"{section}.{f.name}")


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
    detector_feature_dim: int = 0  # > 0 builds adapters for Detections.seed_features (tracker.inputs.features=detector)
    # The adapters read sign(x) log(1 + |x|) of the detector's features: contact_graspnet's run from
    # below 1 to above 1e5 between frames, which a linear adapter on the raw values cannot learn from.
    detector_feature_log: bool = False


@dataclass
class InputsConfig:
    """``tracker.inputs``: what both pipelines take from each frame before they differ."""

    # where the seed and global feature parts come from: the tracker's own encoder, or the detector's
    # backbone (Detections.seed_features / global_feature; a checkpoint with model.detector_feature_dim)
    features: Features = "encoder"
    pose_code: bool = True  # False: grasp features without the 12-d pose code (a checkpoint trained with pose_dropout)
    context_grasps: int = 256  # reference-frame detections that join the targets as attention context
    drop_from_below: bool = True  # drop detections approaching from below (world z up)
    camera_compensation: bool = True  # work in the reference camera's frame (uses Frame.camera_pose)
    # each target's reference neighbourhood: the reference frame's points within this radius of its
    # grasp, the table removed, voxelised; what the hybrid's ICP registers and the geometric refiner compares
    neighbourhood_radius: float = 0.06  # m
    neighbourhood_voxel: float = 0.005  # m


@dataclass
class FollowConfig:
    """``tracker.hybrid.follow`` / ``tracker.pick.follow``: each target's reference side matched with its
    pose code placed at the target's last estimate, against the detections near that estimate."""

    radius: float = 0.15  # m; only detections this near the estimate (doubles, triples, ... while lost; 0 = all)
    context: float = 0.06  # m; only reference context grasps this near the target (0 = all)
    detections: int = 128  # at most this many detections per target, the nearest to its estimate (0 = all)


@dataclass
class VotesConfig:
    """``tracker.hybrid.votes``: the rigid motion the context grasps' best matches vote for (transfer.py)."""

    inlier: float = 0.015  # m: a context match agrees with a motion that brings it this close
    min_inliers: int = 6  # fewer agreeing context matches: no voted motion (the target may be rescued by ICP)
    output_inliers: int = 0  # fewer (but at least min_inliers): the estimate moves, nothing is output
    mutual: bool = True  # votes only from mutual best matches (else every context grasp's best detection)


@dataclass
class AlignConfig:
    """``tracker.hybrid.align``: ICP (open3d; point-to-point, then point-to-plane) of each target's reference
    neighbourhood onto the frame's cloud from the voted motion (tz_gnn/align.py)."""

    dist: float = 0.015  # m; correspondences within it; 0 = no ICP (the votes alone)
    min_fitness: float = 0.3  # below it the voted motion stands
    # > 0: a target without votes.min_inliers votes is aligned from its last estimate and found at this
    # fitness (0 = off)
    rescue: float = 0.7
    point_to_point: bool = True  # a point-to-point pass first (point-to-plane alone diverges from starts 1-3 cm off)
    # False: the second pass point-to-point too (research/studies/public-detections.md, section 9). On clean
    # public detections it lifts paper_pick_placed on seen by +0.06 (the sweep's placed variants set it); the
    # hybrid itself does not gain there (-0.01), so the default stays; not measured on the learned detectors
    point_to_plane: bool = True


@dataclass
class ReacquireConfig:
    """``tracker.hybrid.reacquire``: a target still not found is aligned from each of its ``detections``
    best-scoring detections (the motion that brings its reference grasp onto one, either gripper flip)
    and found at the best fit when ``fitness`` of its points lie within ``check`` m of the cloud.
    The check is tighter than align.dist: at the ICP's own 1.5 cm a wrong patch fits as well."""

    detections: int = 0  # 0 = off; 4 in configs/tracker/gnn_graspnet.yaml
    fitness: float = 0.9
    check: float = 0.005  # m
    # starts only from detections the target's row scores at least this high (None: its best
    # `detections`, whatever they score). The scale is the checkpoint's: 0.6 in
    # configs/tracker/gnn_graspnet.yaml, chosen on val with its checkpoint.
    min_score: Optional[float] = None


@dataclass
class HybridConfig:
    """``tracker.hybrid``: the default pipeline's options (tz_gnn/hybrid.py)."""

    follow: FollowConfig = field(default_factory=FollowConfig)
    votes: VotesConfig = field(default_factory=VotesConfig)
    align: AlignConfig = field(default_factory=AlignConfig)
    reacquire: ReacquireConfig = field(default_factory=ReacquireConfig)


@dataclass
class PickConfig:
    """``tracker.pick``: the paper's pipeline's options (tz_gnn/pick.py)."""

    lost_threshold: Optional[float] = None  # best score below this -> target lost; None = the checkpoint's (val-chosen)
    # "reference" (official pre-processing) | "previous" (paper 4.2: the previous frame's pick) |
    # "follow": the reference side with the pose code of each target's last output, against the
    # detections near it (``follow`` below), as the hybrid places it and the network is trained
    match_to: MatchTo = "reference"
    follow: FollowConfig = field(default_factory=FollowConfig)  # match_to=follow
    # inputs.features=detector: a target takes the seed feature of its anchor, the nearest reference
    # detection (position and rotation: core.anchor_indices), so its pick stands for the anchor: the
    # output is the pick moved by the target's pose relative to the anchor (no effect with the encoder's features)
    anchor_offset: bool = True
    max_jump: float = 0.0  # m; > 0 gates candidates around the last tracked position (not in the paper; 0 = off)
    # match_to=follow: where each target is placed. "output": at its last output. "hybrid" (not in the
    # paper): at the estimate the hybrid pipeline's steps give it (its follow matches' votes, then ICP of
    # its reference neighbourhood; tracker.hybrid.votes / align); the pick is the best-scoring detection
    # within matching cost 1 (dt / 3 cm + dR / 30 deg) of that estimate (the follow step's best where none is), and the
    # next frame is placed at the estimate, not at the output, so a wrong pick does not carry on
    place: Place = "output"
    # place=hybrid: a target whose aligned neighbourhood has less than this share of its points within
    # 5 mm of the cloud outputs nothing in that frame (it is still placed at the estimate; 0 = off)
    place_min_fit: float = 0.0
    # place=hybrid: a target whose estimate's colour fit (the share of its aligned neighbourhood within 5 mm of
    # the cloud at a point within place_colour_tol in RGB) is below place_reacquire_fit, or that has no estimate,
    # is aligned from each of its this many best-scoring follow detections (both gripper flips) and moved to
    # the best colour fit where that reaches place_reacquire_fit and beats the estimate's (0 = off)
    place_reacquire: int = 0
    place_reacquire_fit: float = 0.5
    place_colour_tol: float = 0.3
    # place=hybrid with tracker.refine: a refined output is put back to the unrefined pick where the target's
    # reference neighbourhood placed by the refined pose has the lower colour fit (what place_reacquire counts)
    refine_guard: bool = False


@dataclass
class RefinerConfig:
    """``tracker.refiner``: how each output is refined when ``tracker.refine`` is true."""

    # "memory": the paper's memory-augmented refiner (tz_gnn/refine.py, weights in tracker.checkpoint) |
    # "geometry": the learned local registration of tz_gnn/geo_refine.py (weights in geometry_checkpoint)
    kind: RefinerKind = "memory"
    memory_size: int = 16  # kind=memory: bounded memory pool per target
    geometry_checkpoint: str = "checkpoints/gnn_geo_refiner/refiner.pt"  # kind=geometry: the refiner's weights


# Every option of the flat tracker block before the options were nested, and where it is now
# (TrackerConfig.moved_keys; moved_key_message says so in a sentence).
MOVED_KEYS: Dict[str, str] = {
    "refine_with": "refiner.kind",
    "geo_checkpoint": "refiner.geometry_checkpoint",
    "memory_size": "refiner.memory_size",
    "features": "inputs.features",
    "pose_code": "inputs.pose_code",
    "context_grasps": "inputs.context_grasps",
    "drop_from_below": "inputs.drop_from_below",
    "camera_compensation": "inputs.camera_compensation",
    "align_radius": "inputs.neighbourhood_radius",
    "align_voxel": "inputs.neighbourhood_voxel",
    "lost_threshold": "pick.lost_threshold",
    "match_to": "pick.match_to",
    "anchor_offset": "pick.anchor_offset",
    "max_jump": "pick.max_jump",
    "follow_radius": "hybrid.follow.radius",
    "follow_context": "hybrid.follow.context",
    "follow_detections": "hybrid.follow.detections",
    "transfer_inlier": "hybrid.votes.inlier",
    "transfer_min_inliers": "hybrid.votes.min_inliers",
    "transfer_output_inliers": "hybrid.votes.output_inliers",
    "transfer_mutual": "hybrid.votes.mutual",
    "align_dist": "hybrid.align.dist",
    "align_min_fitness": "hybrid.align.min_fitness",
    "align_rescue": "hybrid.align.rescue",
    "align_point_to_point": "hybrid.align.point_to_point",
    "reacquire": "hybrid.reacquire.detections",
    "reacquire_fitness": "hybrid.reacquire.fitness",
    "reacquire_check": "hybrid.reacquire.check",
    "reacquire_min_score": "hybrid.reacquire.min_score",
}
# Options removed because a study measured that they do not help (the key, and why).
REMOVED_KEYS: Dict[str, str] = {
    "geo_iterations": "one correction a frame is best; a second and third lower the share within 3 cm / 30 deg "
                      "(research/studies/gnn-geometric-refiner.md)",
    "pick": "pick=nearest picked the target's grasp less often than the best score (0.140 against 0.174 on val, "
            "research/studies/gnn-pick-anchors-and-rollouts.md)",
    "pick_margin": "it served pick=nearest, removed (research/studies/gnn-pick-anchors-and-rollouts.md)",
}


def moved_key_message(key: str) -> str | None:
    """For an option of the old flat ``tracker:`` block (``align_dist``), the sentence that says where it
    is now or why it was removed; None for any other key."""
    if key in MOVED_KEYS:
        new = MOVED_KEYS[key]
        also = f" (pick.follow.{new.rsplit('.', 1)[1]} with pick.match_to=follow)" if new.startswith("hybrid.follow.") else ""
        return f"tracker.{key} is now tracker.{new}{also}"
    if key in REMOVED_KEYS:
        return f"tracker.{key} was removed: {REMOVED_KEYS[key]}"
    return None


@dataclass
class TrackerConfig:
    """The ``tracker:`` block of an experiment (name: gnn); the defaults are what ships.

    ``pipeline`` picks the runtime once: ``hybrid`` (the default; tz_gnn/hybrid.py) moves each
    target by the motion its context grasps' correspondences vote for and then aligns its
    reference neighbourhood to the cloud by ICP; ``pick`` (the paper's; tz_gnn/pick.py) outputs
    each target's best-matching detection. Both refine each output (``refine``) with the refiner
    ``refiner.kind`` names. Options shared by both pipelines sit at the top and in ``inputs``; each
    pipeline's own in ``hybrid`` / ``pick``.
    """

    pipeline: Pipeline = "hybrid"
    checkpoint: str = "checkpoints/gnn/gnn.pt"  # repo-relative (or absolute); "" = random weights
    device: str = "cpu"  # "cpu", "cuda", "cuda:N" or "auto" (tracking_zoo.devices.resolve_device)
    # torch's and open3d's threads (0 = their defaults). 1 by default: on a shared 2-core machine two
    # intra-op torch threads contend badly, and open3d's ICP is bit-reproducible only on one thread.
    # This sets both libraries' process-wide values.
    num_threads: int = 1
    refine: bool = True  # False: no refinement
    refiner: RefinerConfig = field(default_factory=RefinerConfig)
    global_features: bool = True
    inputs: InputsConfig = field(default_factory=InputsConfig)
    hybrid: HybridConfig = field(default_factory=HybridConfig)
    pick: PickConfig = field(default_factory=PickConfig)
    model: ModelConfig = field(default_factory=ModelConfig)

    moved_keys: ClassVar[Dict[str, str]] = MOVED_KEYS
    #: Read by the core's config check (tracking_zoo.config.validate_block) for an unknown key.
    moved_key_message: ClassVar[Any] = staticmethod(moved_key_message)

    def __post_init__(self) -> None:
        check_choices(self, "tracker")

    def with_options(self, options: Dict[str, Any]) -> "TrackerConfig":
        """A copy with ``options`` set, by dotted key (``{"pick.lost_threshold": -1e9}``), checked like a
        config file's; an option of the old flat block is a ConfigError that names its new key."""
        from omegaconf import OmegaConf
        from omegaconf.errors import OmegaConfBaseException

        from tracking_zoo.errors import ConfigError

        body = OmegaConf.create({})
        for key, value in options.items():
            message = moved_key_message(key)
            if message:
                raise ConfigError(message)
            OmegaConf.update(body, key, value, force_add=True)
        try:
            return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(self), body))
        except OmegaConfBaseException as exc:
            key = (getattr(exc, "full_key", None) or "").strip(".")
            raise ConfigError(f"tracker.{key}: {str(exc).splitlines()[0]}") from None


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
    detector: Dict[str, Any] = field(default_factory=lambda: {"name": "antipodal", "num_grasps": 1024, "min_score": 0})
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
    pose_dropout: float = 0.0  # share of windows trained without the pose code (for tracker.inputs.pose_code=false)
    # > 0: train for the hybrid pipeline: the reference side's pose code is that of its grasps moved with
    # their objects to each later frame and then off by a random error per object of about this size (m, deg)
    follow_noise_t: float = 0.02
    follow_noise_deg: float = 15.0
    # True: train on the network's own rollouts. A window's later frames are consecutive (at any distance
    # from its reference frame); the first is placed as above, each next one where the network's own
    # detached pick in the frame before puts it: the target at its pick, its object's other grasps moved
    # with it (tracker.pick.match_to=follow's placement, and the hybrid's when its estimate is a wrong grasp)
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
