# The two baselines of Table 1 alone (no tracker checkpoint needed), e.g. on smaller splits:
#   tz sweep configs/sweep/table1_baselines.yaml dataset.splits.seen.sequences=4 ...
sweep: table1_baselines
base: ../experiment/table1.yaml
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
