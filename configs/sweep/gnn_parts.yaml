# What each part of the gnn tracker's default (hybrid) pipeline adds, on Table 1's splits and detector
# (not a paper table):
#   tz sweep configs/sweep/gnn_parts.yaml [detector.name=antipodal]
# gnn: correspondence-voted motion, then ICP alignment of the target's reference neighbourhood
# (hybrid.align.dist), and ICP alone from the last estimate for targets the correspondences do not
# support (hybrid.align.rescue). gnn_no_align: the correspondences alone. align_only: no correspondence
# ever supports a target, so every output is the ICP from the last estimate (what the matches add
# over that is gnn minus align_only).
sweep: gnn_parts
base: ../experiment/table1.yaml
overrides:
  - "tracker.refine=false"
variants:
  gnn: []
  gnn_no_align: [tracker.hybrid.align.dist=0.0]
  align_only: [tracker.hybrid.votes.min_inliers=1000000]
