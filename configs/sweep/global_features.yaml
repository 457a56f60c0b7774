# The paper's Table 5 analogue: identical objects close together.
sweep: global_features
base: ../experiment/global_features.yaml
variants:
  gnn: []
  gnn_no_global: [tracker.global_features=false]
