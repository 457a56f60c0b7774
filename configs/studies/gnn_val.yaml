# Which runtime settings of `gnn` do best on val? (tz sweep configs/studies/gnn_val.yaml [detector.name=graspnet])
sweep: gnn_val
base: ../experiment/quickstart.yaml
overrides:
  - "splits=[val]"
  - "tracker.name=gnn"
  - "eval.record=false"
variants:
  default: []                                            # configs/tracker/gnn.yaml as shipped
  no_refine: [tracker.refine=false]
  no_align: [tracker.align_dist=0.0]                     # the correspondence-voted motion alone
  no_rescue: [tracker.align_rescue=0.0]
  rescue_50: [tracker.align_rescue=0.5]
  align_only: [tracker.transfer_min_inliers=1000000]     # ICP from the last estimate, no correspondences
  point_to_plane_only: [tracker.align_point_to_point=false]  # session 5's ICP (it runs off from starts 1-3 cm away)
  hypotheses_2: [tracker.align_hypotheses=2]             # lost targets also aligned from their best matches' motions
  all_votes: [tracker.transfer_mutual=false]
  context_45mm: [tracker.follow_context=0.045]
  min_inliers_8: [tracker.transfer_min_inliers=8]
  velocity: [tracker.follow_velocity=true]
  follow_pick: [tracker.output=pick, tracker.align_dist=0.0, tracker.lost_threshold=0.7]  # follow, but the best-matching detection
  paper_pick: [tracker.follow=false, tracker.output=pick, tracker.align_dist=0.0, tracker.lost_threshold=1.2]  # the paper's pick, matched to the reference
