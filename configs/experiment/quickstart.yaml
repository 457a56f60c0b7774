# The smallest end-to-end experiment: the quickstart split of moving_synth
# (3 short sequences), the antipodal detector, the gnn tracker. Minutes on 2 cores.
#   tz run configs/experiment/quickstart.yaml [tracker.name=nearest ...]
include: [dataset:moving_synth, detector:antipodal, tracker:gnn]
experiment: quickstart
mode: tracking
seed: 0
splits: [quickstart]
detector: {num_grasps: 1024, min_score: 0}  # trackers compared on all M detections (the floor is for users' clouds)
eval:
  record: true
  record_sequences: 2
  bootstrap_samples: 1000
  detection_cache: true
