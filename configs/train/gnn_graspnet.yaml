# Train the gnn tracker on graspnet's frozen features (configs/tracker/gnn_graspnet.yaml): only the
# heads learn; graspnet's seed and global features are read from the feature cache, filled once for
# a fixed set of training-stream sequences. Fill it first, one process per core:
#   python -m tz_gnn.prefill configs/train/gnn_graspnet.yaml --part 0/2 &
#   python -m tz_gnn.prefill configs/train/gnn_graspnet.yaml --part 1/2
#   tz train tracker configs/train/gnn_graspnet.yaml [train.device=auto ...]
include: [gnn.yaml, ../tracker/gnn_graspnet.yaml]
train:
  out: checkpoints/gnn_graspnet/gnn.pt
  work_dir: runs/train_gnn_graspnet
  detector: {name: graspnet, num_grasps: 1024, min_score: 0}  # trained on all M detections
  sequences: 96           # the fixed set (about 70 MB each in memory while training)
  val_windows: 40
  max_hours: 1.5
