# The `nearest` baseline: per target, the detection nearest to its previous output.
# max_cost (dt / 3 cm + dR / 30 deg) declares a target lost; chosen on the `val`
# split only, with `tz sweep configs/sweep/nearest_val.yaml` (the variant with the
# highest val MGTA; see the table in that sweep's folder).
tracker:
  name: nearest
  max_cost: 4.0
