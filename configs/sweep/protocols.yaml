# The three trackers on the seen split, scored under both protocols: every
# summary carries the strict figures (mgta, ...) and the published ones
# (mgta_published, ...); `tz plot` draws them side by side.
#   tz sweep configs/sweep/protocols.yaml [dataset.splits.seen.sequences=8]
sweep: protocols
base: ../experiment/quickstart.yaml
overrides: ["splits=[seen]"]
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
  gnn: []
