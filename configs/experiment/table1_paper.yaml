# Table 1's experiment with the gnn tracker at the paper's sizes (configs/tracker/gnn_paper.yaml;
# needs `tz train tracker configs/train/gnn_paper.yaml` first, on a GPU).
#   tz run configs/experiment/table1_paper.yaml ['splits=[seen]' tracker.refine=false ...]
include: [table1.yaml, ../tracker/gnn_paper.yaml]
experiment: table1_paper
