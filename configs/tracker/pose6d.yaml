# The `pose6d` baseline (model-free 6D pose tracking, BundleTrack-like).
# Choices made on `val` only: coarse_icp / fitness_tie made no difference on a
# 3-sequence val subset (MGTA 0.964 each), so the cheaper single-scale ICP is kept;
# lost_fitness: `tz sweep configs/sweep/pose6d_val.yaml` (see that file).
tracker:
  name: pose6d
  voxel: 0.005
  icp: point_to_plane
  coarse_icp: false
  fitness_tie: 0.05
  min_fitness: 0.6
  lost_fitness: 0.35
