# Choosing the gnn tracker's runtime settings on the val split, never on a reported split:
#   tz sweep configs/sweep/gnn_val.yaml
# then set them in configs/tracker/gnn.yaml to the variant with the highest val MGTA in the
# sweep's table.md. plugins/tz_gnn/README.md lists what each gave (and with which checkpoint).
sweep: gnn_val
base: ../experiment/quickstart.yaml
overrides:
  - "splits=[val]"
  - "tracker.name=gnn"
  - "eval.record=false"
variants:
  default: []                                            # configs/tracker/gnn.yaml as shipped
  no_refine: [tracker.refine=false]
  mutual: [tracker.transfer_mutual=true]
  context_45mm: [tracker.follow_context=0.045]
  context_80mm: [tracker.follow_context=0.08]
  min_inliers_8: [tracker.transfer_min_inliers=8]
  rotation_pairs: [tracker.transfer_rotation=pairs]
  velocity: [tracker.follow_velocity=true]
  all_detections: [tracker.follow_detections=0]
  follow_pick: [tracker.output=pick, tracker.lost_threshold=0.7]  # follow, but the best-matching detection
  paper_pick: [tracker.follow=false, tracker.output=pick, tracker.lost_threshold=1.2]  # the paper's pick, matched to the reference
