# The paper's Table 1 analogue: seen / similar / novel objects of moving_synth,
# the graspnet detector (the trained baseline, as in the paper) with M = 1024 grasps,
# the gnn tracker (variants in configs/sweep/table1.yaml). detector.name=antipodal
# gives the analytic detector's table.
include: [dataset:moving_synth, detector:graspnet, tracker:gnn]
experiment: table1
mode: tracking
seed: 0
splits: [seen, similar, novel]
detector: {num_grasps: 1024, min_score: 0}  # trackers compared on all M detections (the floor is for users' clouds)
eval:
  record: true
  record_sequences: 1
  bootstrap_samples: 1000
