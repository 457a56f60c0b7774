# Choosing the `nearest` tracker's lost threshold (tracker.max_cost) on the val
# split, never on a reported split:
#   tz sweep configs/sweep/nearest_val.yaml
# then set max_cost in configs/tracker/nearest.yaml to the variant with the
# highest val MGTA in the sweep's table.md. (cost = dt / 3 cm + dR / 30 deg.)
sweep: nearest_val
base: ../experiment/quickstart.yaml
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
