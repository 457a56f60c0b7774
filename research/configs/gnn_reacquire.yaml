# How should the hybrid re-acquire a lost target from its best-matching detections, and does the pick
# pipeline gain from moving each pick by its target's anchor offset? research/studies/gnn-reacquisition.md.
# Table 1's splits with graspnet's frozen features, refine off:
#   tz sweep research/configs/gnn_reacquire.yaml [dataset.splits.seen.sequences=4 ...]
sweep: gnn_reacquire
base: ../../configs/experiment/table1_gnn_graspnet.yaml
overrides:
  - "tracker.refine=false"
  - "tracker.hybrid.reacquire.min_score=null"    # the preset's 0.6 came from this study (score06)
variants:
  no_reacquire: [tracker.hybrid.reacquire.detections=0]
  # accepted on the ICP's own fitness (correspondences within align_dist = 1.5 cm)
  icp_fit70: [tracker.hybrid.reacquire.check=0.0, tracker.hybrid.reacquire.fitness=0.7]
  icp_fit90_top1: [tracker.hybrid.reacquire.detections=1, tracker.hybrid.reacquire.check=0.0]
  icp_fit90: [tracker.hybrid.reacquire.check=0.0]
  icp_fit97_top1: [tracker.hybrid.reacquire.detections=1, tracker.hybrid.reacquire.check=0.0, tracker.hybrid.reacquire.fitness=0.97]
  icp_fit97: [tracker.hybrid.reacquire.check=0.0, tracker.hybrid.reacquire.fitness=0.97]
  # accepted on the share of points within reacquire_check of the cloud
  check5_fit80_top1: [tracker.hybrid.reacquire.detections=1, tracker.hybrid.reacquire.fitness=0.8]
  check5_fit80: [tracker.hybrid.reacquire.fitness=0.8]
  check5_fit90: []                                  # configs/tracker/gnn_graspnet.yaml before its score gate
  check5_fit95: [tracker.hybrid.reacquire.fitness=0.95]
  check5_fit90_top8: [tracker.hybrid.reacquire.detections=8]
  check3_fit90: [tracker.hybrid.reacquire.check=0.003]
  # starts only from detections the target's own row scores at least this high
  score04: [tracker.hybrid.reacquire.min_score=0.4]
  score05: [tracker.hybrid.reacquire.min_score=0.5]
  score06: [tracker.hybrid.reacquire.min_score=0.6]
  score07: [tracker.hybrid.reacquire.min_score=0.7]
  score08: [tracker.hybrid.reacquire.min_score=0.8]
  score06_fit80: [tracker.hybrid.reacquire.min_score=0.6, tracker.hybrid.reacquire.fitness=0.8]
  score06_top8: [tracker.hybrid.reacquire.min_score=0.6, tracker.hybrid.reacquire.detections=8]
  # the pick pipeline, never lost, with and without the anchor offset
  pick_all_no_anchor: [tracker.pipeline=pick, tracker.pick.lost_threshold=-1.0e9, tracker.pick.anchor_offset=false]
  pick_all: [tracker.pipeline=pick, tracker.pick.lost_threshold=-1.0e9]
