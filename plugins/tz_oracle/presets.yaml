# What each preset gives the oracle's options left null (plugins/tz_oracle/defaults.yaml).
# Measured with research/scripts/oracle_realism.py on val's first 3 sequences (120 frames), against
# every label of the frame's objects (research/studies/public-detections.md has the figures).
clean:          # dense labels, small noise: detector recall 0.97, no false detections,
  per_object: 256                  # median nearest-label error 0.31 cm / 2.1 deg
  recall: 1.0
  false_positives: 0.0
  table_share: 0.5
  noise_t: 0.002
  noise_deg: 2.0
realistic:      # set to match contact_graspnet (M = 1024) there: detector recall 0.71, 0.90 of its
  per_object: 256                  # detections admissible to no label, median error of the others to
  recall: 1.0                      # their nearest label 1.75 cm / 7.9 deg. At M = 1024 the false share
  false_positives: 0.92            # fixes the true grasps per frame (1024 x 0.08), so recall and
  table_share: 0.9                 # per_object do not change them; a false grasp laid on an object
  noise_t: 0.019                   # often lies near some label, one on the table never does.
  noise_deg: 6.5                   # The oracle here: recall 0.82, false 0.88, error 1.43 cm / 8.2 deg
