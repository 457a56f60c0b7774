# Table 1 on public detections (issue: trackers compared apart from detection): every tracker gets the
# oracle's detections (the dataset's annotated grasps as posed in each frame; it READS GROUND TRUTH,
# plugins/tz_oracle). One override picks the noise level: detector.preset=clean (the default: dense
# labels, small noise) or detector.preset=realistic (contact_graspnet's recall, false positives and
# noise on val). Both protocols are reported (every summary carries the strict and published MGTA).
#   tz sweep configs/sweep/table1_public.yaml [detector.preset=realistic] [eval.record=false]
sweep: table1_public
base: ../experiment/table1_public.yaml
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
  gnn: []                                    # the hybrid, gnn's default pipeline
  paper_pick: [tracker.pipeline=pick]        # the paper's: each target's best-matching detection, refined
  paper_pick_no_refine: [tracker.pipeline=pick, tracker.refine=false]
  paper_pick_no_global_features: [tracker.pipeline=pick, tracker.global_features=false]
