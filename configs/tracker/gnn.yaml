# The paper's tracker (attentional GNN correspondence + memory-augmented refinement).
# Defaults are the CPU-sized model the shipped checkpoint was trained with.
# The paper's sizes (for GPU users; needs a checkpoint trained with them):
#   model: {part_dim: 256, model_dim: 256, rounds: 4, crop_samples: 256,
#           temporal_dim: 512, temporal_layers: 12, temporal_heads: 8, window: 5}
tracker:
  name: gnn
  checkpoint: checkpoints/gnn/gnn.pt   # repo-relative; "" = random weights (benchmarking only)
  device: cpu                          # cpu | cuda | auto
  refine: true                         # false: correspondence only
  global_features: true
  pose_code: true                      # false: features without the 12-d pose code (needs a checkpoint trained with pose_dropout)
  detector_features: false             # use Detections.seed_features/global_feature when offered
  # Ignored with output=transfer (its support is counted in context matches instead).
  # For output=pick, chosen on val with the step-2400 checkpoint: 1.2 (val MGTA -0.00).
  lost_threshold: 1.2                  # null: the checkpoint's value (chosen on its own val windows)
  context_grasps: 256
  drop_from_below: true
  memory_size: 16
  camera_compensation: true           # work in the reference camera's frame (Frame.camera_pose; helps a moving camera)
  match_to: reference                  # reference | previous (match to each target's pick in the previous frame)
  max_jump: 0.0                        # m; > 0: gate around the last tracked position (an addition; 0 = off)
  pick: argmax                         # argmax | nearest: of the detections within pick_margin of the best score, the one nearest the last output (an addition)
  pick_margin: 0.1
  # follow + output=transfer (additions, not in the paper; tz_gnn/transfer.py), chosen on val
  # (tz sweep configs/sweep/gnn_val.yaml; the table in plugins/tz_gnn/README.md): each target's
  # reference side is matched with its pose code placed at the target's last estimate, and the
  # estimate moves by the rigid motion its context grasps' matches agree on.
  follow: true
  follow_radius: 0.15                  # m; detections this near the estimate (doubles, triples, ... while lost)
  follow_context: 0.06                 # m; reference context grasps this near the target
  follow_detections: 128               # the nearest detections of those (the cost per target)
  follow_velocity: false               # place the reference one more last-motion ahead
  output: transfer                     # pick: the best-matching detection (the paper) | transfer
  transfer_inlier: 0.015               # m
  transfer_min_inliers: 6              # fewer agreeing context matches: lost (or rescued by align), the estimate stays
  transfer_output_inliers: 0           # between min_inliers and this: the estimate moves, nothing is output
  transfer_mutual: true                # mutual best matches only (false: every context grasp's best match)
  transfer_rotation: kabsch            # kabsch (matched centres) | pairs (mean of the matched grasps' rotations)
  # align (an addition, tz_gnn/align.py): ICP (open3d, point-to-point then point-to-plane) of the target's reference
  # neighbourhood, table removed, onto this frame's cloud, from the motion the matches voted for;
  # targets without enough matches are aligned from their last estimate and found at a fitness of
  # align_rescue. Chosen on val (plugins/tz_gnn/README.md); 0 / 0 switch it off.
  align_dist: 0.015                    # m, ICP correspondence distance
  align_radius: 0.06                   # m, the reference neighbourhood
  align_voxel: 0.005                   # m
  align_min_fitness: 0.3               # below: the voted motion stands
  align_rescue: 0.7                    # used only with align_dist > 0
  align_point_to_point: true           # a point-to-point ICP pass first (point-to-plane alone diverges from starts 1-3 cm off)
  align_hypotheses: 0                  # > 0: lost targets are also aligned from their n best own / context matches (val: + on graspnet, - on antipodal)
  align_hypothesis_fitness: 0.0        # the fitness those need (0: align_rescue)
  num_threads: 1                       # torch and open3d threads (process-wide; 1: bit-reproducible ICP); 0 = their defaults
  model:
    part_dim: 64
    model_dim: 128
    rounds: 2
    heads: 4
    crop_samples: 64
    crop_radius: 0.05
    crop_hmin: -0.02
    crop_hmax: 0.06
    encoder_points: 2048
    crop_points: 4096
    temporal_dim: 128
    temporal_layers: 2
    temporal_heads: 4
    window: 4
    detector_feature_dim: 0
    refine_geometry: 0                 # > 0: the refiner also encodes the crops (a checkpoint trained with it; tried, not shipped)
