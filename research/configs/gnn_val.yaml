# Which runtime settings of `gnn` do best on val? (tz sweep research/configs/gnn_val.yaml [detector.name=graspnet])
sweep: gnn_val
base: ../../configs/experiment/quickstart.yaml
overrides:
  - "splits=[val]"
  - "tracker.name=gnn"
  - "eval.record=false"
variants:
  default: []                                            # tz_gnn/defaults.yaml as shipped
  no_refine: [tracker.refine=false]
  no_align: [tracker.hybrid.align.dist=0.0]                     # the correspondence-voted motion alone
  no_rescue: [tracker.hybrid.align.rescue=0.0]
  rescue_50: [tracker.hybrid.align.rescue=0.5]
  align_only: [tracker.hybrid.votes.min_inliers=1000000]     # ICP from the last estimate, no correspondences
  point_to_plane_only: [tracker.hybrid.align.point_to_point=false]  # point-to-plane ICP alone (it runs off from starts 1-3 cm away)
  all_votes: [tracker.hybrid.votes.mutual=false]
  context_45mm: [tracker.hybrid.follow.context=0.045]
  min_inliers_8: [tracker.hybrid.votes.min_inliers=8]
  paper_pick: [tracker.pipeline=pick]                    # the paper's pick, the checkpoint's lost threshold
  paper_pick_12: [tracker.pipeline=pick, tracker.pick.lost_threshold=1.2]
