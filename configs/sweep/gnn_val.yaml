# Choosing the gnn tracker's lost threshold (tracker.lost_threshold, on the
# correspondence score S = <f1, f2> / d) on the val split, never on a reported split:
#   tz sweep configs/sweep/gnn_val.yaml
# then set lost_threshold in configs/tracker/gnn.yaml to the variant with the
# highest val MGTA in the sweep's table.md (null keeps the checkpoint's own value,
# which training chose on its own val windows).
sweep: gnn_val
base: ../experiment/quickstart.yaml
overrides:
  - "splits=[val]"
  - "tracker.name=gnn"
  - "eval.record=false"
variants:
  th_checkpoint: [tracker.lost_threshold=null]
  th_never: [tracker.lost_threshold=-1000000000.0]
  th_0_2: [tracker.lost_threshold=0.2]
  th_0_4: [tracker.lost_threshold=0.4]
  th_0_6: [tracker.lost_threshold=0.6]
  th_0_8: [tracker.lost_threshold=0.8]
