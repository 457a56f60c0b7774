# Choosing the gnn tracker's matching side and lost threshold (tracker.match_to,
# tracker.lost_threshold, on the correspondence score S = <f1, f2> / d) on the val
# split, never on a reported split:
#   tz sweep configs/sweep/gnn_val.yaml
# then set them in configs/tracker/gnn.yaml to the variant with the highest val MGTA
# in the sweep's table.md (lost_threshold null keeps the checkpoint's own value, which
# training chose on its own val windows).
sweep: gnn_val
base: ../experiment/quickstart.yaml
overrides:
  - "splits=[val]"
  - "tracker.name=gnn"
  - "eval.record=false"
variants:
  ref_checkpoint: [tracker.match_to=reference, tracker.lost_threshold=null]
  ref_never: [tracker.match_to=reference, tracker.lost_threshold=-1000000000.0]
  ref_1_0: [tracker.match_to=reference, tracker.lost_threshold=1.0]
  ref_1_2: [tracker.match_to=reference, tracker.lost_threshold=1.2]
  prev_checkpoint: [tracker.match_to=previous, tracker.lost_threshold=null]
  prev_nearest_checkpoint: [tracker.match_to=previous, tracker.pick=nearest, tracker.pick_margin=0.3, tracker.lost_threshold=null]
