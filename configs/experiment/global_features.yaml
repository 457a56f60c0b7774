# The paper's Table 5 analogue: scenes of 2-4 identical objects placed close
# together (split `identical`), graspnet detections, gnn with and without global
# features (variants in configs/sweep/global_features.yaml).
include: [dataset:moving_synth, detector:graspnet, tracker:gnn]
experiment: global_features
mode: tracking
seed: 0
splits: [identical]
detector: {num_grasps: 1024, min_score: 0}  # trackers compared on all M detections (the floor is for users' clouds)
eval:
  record: true
  record_sequences: 1
  bootstrap_samples: 1000
