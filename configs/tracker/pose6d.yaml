# The `pose6d` baseline (model-free 6D pose tracking, BundleTrack-like).
# min_fitness / lost_fitness are chosen on the `val` split only
# (`tz sweep configs/sweep/pose6d_val.yaml`; see the comment there).
tracker:
  name: pose6d
  voxel: 0.005
  icp: point_to_plane
  min_fitness: 0.6
  lost_fitness: 0.35
