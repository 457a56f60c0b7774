# The `nearest` baseline: per target, the detection nearest to its previous output.
# max_cost (cost = dt / 3 cm + dR / 30 deg of the nearest detection) declares a target
# lost. Chosen on the `val` split only (10 sequences x 40 frames), with the antipodal
# detector (M = 1024, side-on normals):
#   tz sweep configs/studies/nearest_val.yaml
# val MGTA by max_cost: 0.5: 0.01, 1.0: 0.06, 1.5: 0.03, 2: -0.12, 3: -0.38, 4: -0.49,
# 6: -0.56, none (1000): -0.58  ->  1.0 (coverage 0.09 on val, detector recall 0.54: the
# nearest detection drifts off the target within a few frames, so it is mostly lost).
tracker:
  name: nearest
  max_cost: 1.0
