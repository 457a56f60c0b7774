# The `nearest` baseline: per target, the detection nearest to its previous output.
# max_cost (cost = dt / 3 cm + dR / 30 deg of the nearest detection) declares a target lost;
# chosen on `val` only (tz sweep research/configs/nearest_val.yaml; research/studies/baseline-thresholds.md).
tracker:
  name: nearest
  max_cost: 1.0
