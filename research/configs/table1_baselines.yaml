# Table 1's two baselines alone, without a tracker checkpoint, e.g. on smaller splits (tz sweep research/configs/table1_baselines.yaml dataset.splits.seen.sequences=4 ...)
sweep: table1_baselines
base: ../../configs/experiment/table1.yaml
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
