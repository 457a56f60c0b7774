# The gnn tracker on graspnet's frozen features: the grasp features' seed and global parts are the
# graspnet detector's own 256-d point features (Detections.seed_features / global_feature), so it
# runs only with detector.name=graspnet. Its checkpoint: tz train tracker configs/train/gnn_graspnet.yaml.
# Its matches re-acquire lost targets (hybrid.reacquire; with the encoder's features they do not help:
# research/studies/gnn-reacquisition.md).
include: [tracker:gnn]
tracker:
  checkpoint: checkpoints/gnn_graspnet/gnn.pt
  inputs: {features: detector}
  model: {detector_feature_dim: 256}
  hybrid:
    reacquire:
      detections: 4
      min_score: 0.6   # on this checkpoint's score scale (research/studies/gnn-reacquisition.md)
