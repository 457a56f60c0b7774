# The analytic detector: antipodal pairs on the observed cloud, no training (plugin tz_antipodal).
#   python benchmarks/bench_antipodal.py   -> ms/frame at 20000 points, M = 1024
detector:
  name: antipodal
  num_grasps: 1024        # M: exactly M grasps, fewer only when fewer valid ones exist
  voxel_size: 0.005       # working cloud (m)
  normal_radius: 0.015    # open3d normal estimation radius (m)
  num_seeds: 1500         # seeds per frame, off the table plane
  max_mu: 1.2             # pairs kept up to this friction coefficient
  depth: 0.02             # finger depth beyond the grasp centre (m)
  tilts_deg: [0.0, -30.0, 30.0]  # approach tilts about the closing axis (0 = from the camera's side)
  table_min_share: 0.2    # the dominant plane is the table when it holds this share of points
  side_normals: true      # also pair round sections by their side-on normals (partial views)
  # Measured (tz run configs/experiment/detector_eval.yaml [detector.side_normals=false], 100 frames
  # per split): AP0.4 / AP0.8 with it seen 0.110 / 0.288, similar 0.132 / 0.379, novel 0.172 / 0.355;
  # without seen 0.074 / 0.386, similar 0.145 / 0.462, novel 0.038 / 0.339. It finds the grasps the
  # plain test misses (tracking recall on similar 0.29 -> 0.50: benchmarks/bench_detector_recall.py)
  # but they rank among the top 50 and hold less often at mu 0.8.
  seed: 0
