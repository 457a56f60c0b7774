# Which lost threshold (tracker.lost_fitness, ICP fitness) gives `pose6d` its best val MGTA? (tz sweep research/configs/pose6d_val.yaml)
sweep: pose6d_val
base: ../../configs/experiment/quickstart.yaml
overrides:
  - "splits=[val]"
  - "tracker.name=pose6d"
  - "eval.record=false"
variants:
  fit_0.15: [tracker.lost_fitness=0.15]
  fit_0.25: [tracker.lost_fitness=0.25]
  fit_0.35: [tracker.lost_fitness=0.35]
  fit_0.5: [tracker.lost_fitness=0.5]
