# The `pose6d` baseline (model-free 6D pose tracking, BundleTrack-like). icp_dist and
# lost_fitness were chosen on `val` only (research/configs/pose6d_val*.yaml;
# research/studies/baseline-thresholds.md).
tracker:
  name: pose6d
  voxel: 0.005
  icp: point_to_plane
  icp_dist: 0.015
  coarse_icp: false
  fitness_tie: 0.05
  min_fitness: 0.6
  lost_fitness: 0.35
