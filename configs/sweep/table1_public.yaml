# Table 1 on public detections (trackers compared apart from detection): every tracker gets the
# oracle's detections (the dataset's annotated grasps as posed in each frame; it READS GROUND TRUTH,
# plugins/tz_oracle). One override picks the noise level: detector.preset=clean (the default: dense
# labels, small noise) or detector.preset=realistic (contact_graspnet's recall, false positives and
# noise on val). Both protocols are reported (every summary carries the strict and published MGTA).
# The paper's pipeline runs as in configs/sweep/table1.yaml (pose code placed at each target's last
# output, never lost, the geometric refiner) but on the gnn's own encoder features and checkpoint
# (checkpoints/gnn/gnn.pt): the oracle's detections carry no backbone features. The *_oracle_trained
# variants run the same with checkpoints/gnn_oracle/gnn.pt, that checkpoint fine-tuned on the oracle's
# clean detections of the training stream (configs/train/gnn_oracle.yaml). The *_placed variants run those
# with each target placed at the hybrid's estimate (votes, then ICP of its reference neighbourhood), the
# pick kept near it (matching cost 1), and no output where the aligned neighbourhood fits the cloud poorly
# (tracker.pick.place=hybrid, place_min_fit=0.7; not in the paper; research/studies/public-detections.md, section 7),
# the estimate's ICP point-to-point in both passes (hybrid.align.point_to_plane=false: +0.06 on seen, section 9),
# and a target whose estimate's colour fit is low re-aligned from its 8 best-scoring detections, kept at the best
# colour fit (tracker.pick.place_reacquire=8, section 11); in paper_pick_placed a refined output whose placed
# neighbourhood fits the colours worse than its pick's is put back to the pick (tracker.pick.refine_guard, section 12).
#   tz sweep configs/sweep/table1_public.yaml [detector.preset=realistic] [eval.record=false]
sweep: table1_public
base: ../experiment/table1_public.yaml
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
  gnn: []                                    # the hybrid, gnn's default pipeline
  paper_pick: [tracker.pipeline=pick, tracker.pick.match_to=follow, tracker.pick.lost_threshold=-1.0e9,
               tracker.refiner.kind=geometry]
  paper_pick_no_refine: [tracker.pipeline=pick, tracker.pick.match_to=follow, tracker.pick.lost_threshold=-1.0e9,
                         tracker.refine=false]
  paper_pick_no_global_features: [tracker.pipeline=pick, tracker.pick.match_to=follow,
                                  tracker.pick.lost_threshold=-1.0e9, tracker.refiner.kind=geometry,
                                  tracker.global_features=false]
  paper_pick_oracle_trained: [tracker.pipeline=pick, tracker.pick.match_to=follow, tracker.pick.lost_threshold=-1.0e9,
                              tracker.refiner.kind=geometry, tracker.checkpoint=checkpoints/gnn_oracle/gnn.pt]
  paper_pick_oracle_trained_no_refine: [tracker.pipeline=pick, tracker.pick.match_to=follow,
                                        tracker.pick.lost_threshold=-1.0e9, tracker.refine=false,
                                        tracker.checkpoint=checkpoints/gnn_oracle/gnn.pt]
  paper_pick_placed: [tracker.pipeline=pick, tracker.pick.match_to=follow, tracker.pick.lost_threshold=-1.0e9,
                      tracker.refiner.kind=geometry, tracker.checkpoint=checkpoints/gnn_oracle/gnn.pt,
                      tracker.pick.place=hybrid, tracker.pick.place_min_fit=0.7,
                      tracker.hybrid.align.point_to_plane=false, tracker.pick.place_reacquire=8,
                      tracker.pick.refine_guard=true]
  paper_pick_placed_no_refine: [tracker.pipeline=pick, tracker.pick.match_to=follow, tracker.pick.lost_threshold=-1.0e9,
                                tracker.refine=false, tracker.checkpoint=checkpoints/gnn_oracle/gnn.pt,
                                tracker.pick.place=hybrid, tracker.pick.place_min_fit=0.7,
                                tracker.hybrid.align.point_to_plane=false, tracker.pick.place_reacquire=8]
