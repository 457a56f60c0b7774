# The paper's Table 5 analogue: identical objects close together. pick / pick_no_global: the paper's
# pipeline (tracker.pipeline=pick), where the network decides every output; gnn / gnn_no_global: the
# default hybrid pipeline, whose ICP decides most outputs.
sweep: global_features
base: ../experiment/global_features.yaml
variants:
  pick: [tracker.pipeline=pick]
  pick_no_global: [tracker.pipeline=pick, tracker.global_features=false]
  gnn: []
  gnn_no_global: [tracker.global_features=false]
