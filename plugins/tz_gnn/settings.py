"""Config dataclasses of the gnn tracker and its training (light: no torch).

All field types are OmegaConf-compatible. ``ModelConfig`` fixes the
architecture; a checkpoint stores it and loading refuses a different one.
The defaults are the CPU-sized model, chosen by measurement (see
``benchmarks/bench_gnn.py``); ``configs/tracker/gnn.yaml`` documents the
paper's sizes (part_dim 256 -> 4C = 1024, model_dim 256, 4 rounds = 8 layers,
256 crop samples, 12 temporal layers of width 512).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional


@dataclass
class ModelConfig:
    """Architecture sizes."""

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
    detector_feature_dim: int = 0  # > 0 builds adapters for Detections.seed_features
    # > 0: the refiner also encodes each frame's crop and the target's reference crop (this width;
    # tz_gnn/refine.py); 0: features only (the checkpoints trained before it existed)
    refine_geometry: int = 0


@dataclass
class TrackerConfig:
    """The ``tracker:`` block of an experiment (name: gnn).

    The defaults here are the paper's pipeline (pick the best-matching detection);
    ``configs/tracker/gnn.yaml``, the configuration experiments use, switches on the
    val-chosen additions (``follow``, ``output=transfer``).
    """

    checkpoint: str = "checkpoints/gnn/gnn.pt"  # repo-relative (or absolute); "" = random weights
    device: str = "cpu"  # "cpu", "cuda" or "auto"
    refine: bool = True  # False: correspondence only
    global_features: bool = True
    pose_code: bool = True  # False: grasp features without the 12-d pose code (a checkpoint trained with pose_dropout)
    detector_features: bool = False  # use Detections.seed_features/global_feature when offered
    lost_threshold: Optional[float] = None  # best score below this -> target lost; None = the checkpoint's (val-chosen)
    context_grasps: int = 256  # reference-frame detections that join the targets as attention context
    drop_from_below: bool = True  # drop detections approaching from below (world z up)
    memory_size: int = 16  # bounded memory pool per target
    camera_compensation: bool = True  # work in the reference camera's frame (uses Frame.camera_pose)
    match_to: str = "reference"  # "reference" (official pre-processing) | "previous" (paper 4.2: the previous frame's pick)
    # "argmax": the best-scoring detection | "nearest": among the detections scoring within
    # pick_margin of the best, the one nearest the target's last output (not in the paper)
    pick: str = "argmax"
    pick_margin: float = 0.1
    max_jump: float = 0.0  # m; > 0 gates candidates around the last tracked position (not in the paper; 0 = off)
    # follow (not in the paper): match each target's reference side with its pose code moved onto the
    # target's last estimate, so the network sees a small displacement however far the object went
    follow: bool = False
    follow_radius: float = 0.0  # m; follow: only detections this near the last estimate (grows while lost; 0 = all)
    follow_context: float = 0.0  # m; follow: only reference context grasps this near the target (0 = all)
    follow_detections: int = 0  # follow: at most this many detections per target, the nearest to its estimate (0 = all)
    follow_velocity: bool = False  # follow: place the reference at the estimate moved once more by its last motion
    # "pick": the best-matching detection (the paper) | "transfer" (needs follow): the estimate moved by the
    # motion the matches of the target's context grasps agree on (tz_gnn/transfer.py; not in the paper)
    output: str = "pick"
    transfer_inlier: float = 0.015  # m: a context match agrees with a motion that brings it this close
    transfer_min_inliers: int = 3  # fewer agreeing context matches: the estimate stays and the target is lost
    transfer_output_inliers: int = 0  # fewer (but at least min_inliers): the estimate moves, nothing is output
    transfer_mutual: bool = True  # votes only from mutual best matches (else every context grasp's best detection)
    transfer_rotation: str = "kabsch"  # "kabsch": fitted to the matched centres | "pairs": mean of the matched grasps' rotations
    # > 0 (needs output=transfer): the transferred estimate is refined by ICP (open3d; point-to-point, then point-to-plane) of the
    # target's reference neighbourhood (align_radius, table removed) onto this frame's cloud, with
    # correspondences within align_dist m; kept when its fitness reaches align_min_fitness (tz_gnn/align.py)
    align_dist: float = 0.0
    align_radius: float = 0.06  # m
    align_voxel: float = 0.005  # m
    align_min_fitness: float = 0.3
    # > 0: a target without transfer_min_inliers context matches is aligned from its last estimate
    # and found when the fit reaches this fitness (0 = off)
    align_rescue: float = 0.0
    # > 0 (with align_rescue): a target being rescued is also aligned from the motions its best
    # matches imply: its own this many top-scoring detections and this many of its context grasps'
    # best mutual matches, each grasp pair D, P giving D P^-1 (and D F P^-1, the gripper flipped);
    # the best fit wins (re-acquisition after the object moved away from the last estimate)
    align_hypotheses: int = 0
    align_hypothesis_fitness: float = 0.0  # the fitness a hypothesis must reach (0: align_rescue)
    # a point-to-point ICP pass before the point-to-plane one (false: point-to-plane alone, as before)
    align_point_to_point: bool = True
    # torch's and open3d's threads (0 = their defaults). 1 by default: on a shared 2-core machine two
    # intra-op torch threads contend badly (measured 7x slower under load), and open3d's ICP is
    # bit-reproducible only on one thread. This sets both libraries' process-wide values.
    num_threads: int = 1
    model: ModelConfig = field(default_factory=ModelConfig)


@dataclass
class TrainConfig:
    """The ``train:`` block of ``configs/train/gnn.yaml``."""

    out: str = "checkpoints/gnn/gnn.pt"  # where the checkpoint goes (repo-relative or absolute)
    work_dir: str = "runs/train_gnn"  # periodic checkpoints, log, rerun recording
    data: str = "own"  # "own" (primitives) | "own_antipodal" (library train set + antipodal detector); tz_gnn/synth.py
    #                    | "moving_synth" (its training stream + antipodal detector; tz_gnn/stream_windows.py)
    # moving_synth: scale of the stream's augmentation (1 = the paper's ranges). 0 by default: fresh
    # sequences already vary, and augmenting forces a detection per window (3x the data cost on a CPU)
    augment: float = 0.0
    stream_frames: int = 40  # moving_synth: frames per generated sequence (the benchmark's length); gaps reach it
    steps: int = 20000
    max_hours: float = 3.0  # stop (and save) after this wall time
    lr: float = 1e-3
    weight_decay: float = 1e-4
    targets: int = 30  # K reference grasps per window (padded by repetition)
    grasps_per_frame: int = 256  # detected grasps per training frame
    tau: float = 0.1
    beta: float = 1.0
    global_dropout: float = 0.25  # share of windows trained without global features (for the ablation)
    pose_dropout: float = 0.0  # share of windows trained without the pose code (for tracker.pose_code=false)
    # > 0: train for tracker.follow: the reference side's pose code is that of its grasps moved with their
    # objects to each later frame and then off by a random error per object of about this size (m, deg)
    follow_noise_t: float = 0.0
    follow_noise_deg: float = 0.0
    refine_after: int = 300  # steps of correspondence only before the refinement loss joins
    # what the refiner is trained on: "pick" (each frame's top-1 match, the paper's pipeline) |
    # "noisy_truth" (the target's true pose off by about refine_noise_t m / refine_noise_deg deg per
    # frame, what tracker.output=transfer hands it)
    refine_input: str = "pick"
    refine_noise_t: float = 0.01
    refine_noise_deg: float = 10.0
    refine_only: bool = False  # train only the refiner (the features and the GNN stay as they are)
    # a shipped checkpoint to start from when work_dir holds no last.pt: its weights, steps, wall time
    # and phases (from its manifest) carry over, the optimiser starts afresh ("" = from scratch)
    init: str = ""
    refine_gate: float = 0.05  # m; a pick farther than this from the truth gets no refinement loss
    val_windows: int = 40
    val_every: int = 500
    save_every: int = 200
    log_every: int = 20
    seed: int = 0
    device: str = "auto"
    num_threads: int = 1
    resume: bool = True
