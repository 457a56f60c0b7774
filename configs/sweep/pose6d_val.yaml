# Choosing the `pose6d` tracker's lost threshold (tracker.lost_fitness, the ICP
# fitness below which a target is declared lost) on the val split only:
#   tz sweep configs/sweep/pose6d_val.yaml
# then set lost_fitness in configs/tracker/pose6d.yaml to the variant with the
# highest val MGTA in the sweep's table.md.
sweep: pose6d_val
base: ../experiment/quickstart.yaml
overrides:
  - "splits=[val]"
  - "tracker.name=pose6d"
  - "eval.record=false"
variants:
  fit_0.15: [tracker.lost_fitness=0.15]
  fit_0.25: [tracker.lost_fitness=0.25]
  fit_0.35: [tracker.lost_fitness=0.35]
  fit_0.5: [tracker.lost_fitness=0.5]
