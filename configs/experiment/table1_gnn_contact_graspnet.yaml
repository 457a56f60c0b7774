# Table 1's experiment (configs/experiment/table1.yaml) with the contact_graspnet detector and the gnn
# tracker on its frozen features (configs/tracker/gnn_contact_graspnet.yaml, its checkpoint from
# `tz train tracker configs/train/gnn_contact_graspnet.yaml`).
#   tz run configs/experiment/table1_gnn_contact_graspnet.yaml ['splits=[seen]' ...]
include: [dataset:moving_synth, detector:contact_graspnet, ../tracker/gnn_contact_graspnet.yaml]
experiment: table1_gnn_contact_graspnet
mode: tracking
seed: 0
splits: [seen, similar, novel]
detector: {num_grasps: 1024, threads: 1, min_score: 0}  # trackers compared on all M detections
eval:
  record: true
  record_sequences: 1
  bootstrap_samples: 1000
