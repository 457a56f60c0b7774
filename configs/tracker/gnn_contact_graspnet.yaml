# The gnn tracker on contact_graspnet's frozen features: the grasp features' seed and global parts are
# the contact_graspnet detector's own 128-d backbone point features (Detections.seed_features /
# global_feature), so it runs only with detector.name=contact_graspnet. Its checkpoint:
# tz train tracker configs/train/gnn_contact_graspnet.yaml.
include: [tracker:gnn]
tracker:
  checkpoint: checkpoints/gnn_contact_graspnet/gnn.pt
  inputs: {features: detector}
  model: {detector_feature_dim: 128, detector_feature_log: true}
  hybrid:
    reacquire:
      detections: 4
      min_score: 0.6   # on this checkpoint's score scale, chosen on val (research/studies/gnn-contact-graspnet-features.md)
