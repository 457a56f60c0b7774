# The paper's Table 1 analogue: seen / similar / novel objects of moving_synth,
# the antipodal detector with M = 1024 grasps, the gnn tracker (variants in
# configs/sweep/table1.yaml).
include: [../dataset/moving_synth.yaml, ../detector/antipodal.yaml, ../tracker/gnn.yaml]
experiment: table1
mode: tracking
seed: 0
splits: [seen, similar, novel]
detector: {num_grasps: 1024}
eval:
  record: true
  record_sequences: 1
  bootstrap_samples: 1000
