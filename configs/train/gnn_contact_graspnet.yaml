# Train the gnn tracker on contact_graspnet's frozen features (configs/tracker/gnn_contact_graspnet.yaml):
# only the heads learn; the detector's seed and global features are read from the feature cache, filled
# once for a fixed set of training-stream sequences. Fill it first, one process per core:
#   python -m tz_gnn.prefill configs/train/gnn_contact_graspnet.yaml --part 0/2 &
#   python -m tz_gnn.prefill configs/train/gnn_contact_graspnet.yaml --part 1/2
#   tz train tracker configs/train/gnn_contact_graspnet.yaml [train.device=auto ...]
include: [gnn.yaml, ../tracker/gnn_contact_graspnet.yaml]
train:
  out: checkpoints/gnn_contact_graspnet/gnn.pt
  work_dir: runs/train_gnn_contact_graspnet
  detector: {name: contact_graspnet, num_grasps: 1024, threads: 1, min_score: 0}  # trained on all M detections
  sequences: 48           # the fixed set; contact_graspnet costs about 1.3 s of one core a frame
  val_windows: 40
  max_hours: 1.0
