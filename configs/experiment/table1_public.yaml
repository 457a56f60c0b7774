# Table 1 on public detections: the oracle detector (it READS GROUND TRUTH: the dataset's annotated
# grasps as posed in each frame, plugins/tz_oracle) so that trackers are compared apart from detection;
# detector.preset=clean (the default: dense labels, small noise) or realistic (contact_graspnet's
# recall, false positives and noise on val). Variants: configs/sweep/table1_public.yaml.
include: [dataset:moving_synth, detector:oracle, tracker:gnn]
experiment: table1_public
mode: tracking
seed: 0
splits: [seen, similar, novel]
detector: {num_grasps: 1024}
eval:
  record: true
  record_sequences: 1
  bootstrap_samples: 1000
