# What each preset gives the oracle's options left null (plugins/tz_oracle/defaults.yaml).
clean:
  per_object: 256
  recall: 1.0
  false_positives: 0.0
  noise_t: 0.002
  noise_deg: 2.0
realistic:    # to be measured
  per_object: 256
  recall: 1.0
  false_positives: 0.0
  noise_t: 0.002
  noise_deg: 2.0
