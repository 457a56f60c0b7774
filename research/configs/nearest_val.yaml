# Which lost threshold (tracker.max_cost) gives `nearest` its best val MGTA? (tz sweep research/configs/nearest_val.yaml)
sweep: nearest_val
base: ../../configs/experiment/quickstart.yaml
overrides:
  - "splits=[val]"
  - "tracker.name=nearest"
  - "eval.record=false"
variants:
  cost_0.5: [tracker.max_cost=0.5]
  cost_1: [tracker.max_cost=1.0]
  cost_1.5: [tracker.max_cost=1.5]
  cost_2: [tracker.max_cost=2.0]
  cost_3: [tracker.max_cost=3.0]
  cost_4: [tracker.max_cost=4.0]
  cost_6: [tracker.max_cost=6.0]
  cost_inf: [tracker.max_cost=1000.0]
