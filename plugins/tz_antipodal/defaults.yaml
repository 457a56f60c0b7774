# The analytic detector: antipodal pairs on the observed cloud, no training (plugin tz_antipodal).
#   python benchmarks/bench_antipodal.py   -> ms/frame at 20000 points, M = 1024
detector:
  name: antipodal
  num_grasps: 1024        # M: exactly M grasps, fewer only when fewer valid ones exist
  min_score: 0.1          # grasps scoring below are not returned (0 keeps all); AP unchanged on val (research/studies/detector-min-score.md)
  voxel_size: 0.005       # working cloud (m)
  normal_radius: 0.015    # open3d normal estimation radius (m)
  num_seeds: 1500         # seeds per frame, off the table plane
  max_mu: 1.2             # pairs kept up to this friction coefficient
  depth: 0.02             # finger depth beyond the grasp centre (m)
  tilts_deg: [0.0, -30.0, 30.0]  # approach tilts about the closing axis (0 = from the camera's side)
  table_min_share: 0.2    # the dominant plane is the table when it holds this share of points
  side_normals: true      # also pair round sections by their side-on normals (partial views;
                          # research/studies/antipodal-side-normals.md)
  seed: 0
