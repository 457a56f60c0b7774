# The `pose6d` baseline (model-free 6D pose tracking, BundleTrack-like).
# Choices made on `val` only (full val, 10 sequences x 40 frames, antipodal M = 1024):
#   tz sweep configs/studies/pose6d_val_registration.yaml
#   val MGTA: icp_dist 1.5 cm 0.57, 3 cm 0.50, 4.5 cm 0.41, 3 cm + coarse pass 0.53
#   -> icp_dist 0.015, no coarse pass. (coarse_icp / fitness_tie made no difference on a
#   3-sequence subset, MGTA 0.964 each.)
#   lost_fitness: `tz sweep configs/studies/pose6d_val.yaml dataset.splits.val.sequences=4
#   dataset.splits.val.frames=20`: val MGTA 0.62-0.63 for 0.15 / 0.25 / 0.35 / 0.5 (ICP
#   fitness is nearly always 0 or 1 here), so the middle value 0.35 is kept.
tracker:
  name: pose6d
  voxel: 0.005
  icp: point_to_plane
  icp_dist: 0.015
  coarse_icp: false
  fitness_tie: 0.05
  min_fitness: 0.6
  lost_fitness: 0.35
