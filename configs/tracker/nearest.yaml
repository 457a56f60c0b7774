# The `nearest` baseline: per target, the detection nearest to its previous output.
# max_cost (cost = dt / 3 cm + dR / 30 deg of the nearest detection) declares a target
# lost. Chosen on the `val` split only, with the antipodal detector (M = 1024):
#   tz sweep configs/sweep/nearest_val.yaml dataset.splits.val.sequences=4 dataset.splits.val.frames=20
# val MGTA by max_cost: 0.5: 0.02, 1.0: 0.02, 1.5: 0.07, 2: -0.08, 3: -0.33, 4: -0.46,
# 6: -0.50, none (1000): -0.54  ->  1.5 (coverage 0.20 on val: mostly lost, because the
# antipodal detections rarely come close to the references: detector recall 0.45).
tracker:
  name: nearest
  max_cost: 1.5
