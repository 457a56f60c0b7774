# Which ICP registration settings of `pose6d` do best on val? (tz sweep research/configs/pose6d_val_registration.yaml)
sweep: pose6d_val_registration
base: ../../configs/experiment/quickstart.yaml
overrides:
  - "splits=[val]"
  - "tracker.name=pose6d"
  - "eval.record=false"
variants:
  d15: [tracker.icp_dist=0.015]
  d30: [tracker.icp_dist=0.03]
  d45: [tracker.icp_dist=0.045]
  d30_coarse: [tracker.icp_dist=0.03, tracker.coarse_icp=true]
