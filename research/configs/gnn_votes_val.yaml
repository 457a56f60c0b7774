# Does another vote setting let the contact_graspnet checkpoint's votes add more over ICP alone?
# research/studies/gnn-contact-graspnet-features.md. val (12 sequences), refine off: transfer_min_inliers
# (agreeing votes needed for a voted motion) x transfer_inlier (how close a vote must agree); the
# defaults are 6 and 0.015 m.
#   tz --quiet sweep research/configs/gnn_votes_val.yaml eval.record=false sweep.backend=ray
sweep: gnn_votes_val
base: ../../configs/experiment/table1_gnn_contact_graspnet.yaml
overrides: ['splits=[val]', dataset.splits.val.sequences=12, tracker.refine=false]
variants:
  i3_d010: [tracker.hybrid.votes.min_inliers=3, tracker.hybrid.votes.inlier=0.01]
  i3_d015: [tracker.hybrid.votes.min_inliers=3, tracker.hybrid.votes.inlier=0.015]
  i3_d025: [tracker.hybrid.votes.min_inliers=3, tracker.hybrid.votes.inlier=0.025]
  i6_d010: [tracker.hybrid.votes.min_inliers=6, tracker.hybrid.votes.inlier=0.01]
  i6_d015: [tracker.hybrid.votes.min_inliers=6, tracker.hybrid.votes.inlier=0.015]
  i6_d025: [tracker.hybrid.votes.min_inliers=6, tracker.hybrid.votes.inlier=0.025]
  i10_d010: [tracker.hybrid.votes.min_inliers=10, tracker.hybrid.votes.inlier=0.01]
  i10_d015: [tracker.hybrid.votes.min_inliers=10, tracker.hybrid.votes.inlier=0.015]
  i10_d025: [tracker.hybrid.votes.min_inliers=10, tracker.hybrid.votes.inlier=0.025]
  align_only: [tracker.hybrid.votes.min_inliers=1000000, tracker.hybrid.reacquire.detections=0]
