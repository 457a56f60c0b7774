# Table 1's experiment with the gnn tracker on graspnet's frozen features (configs/tracker/gnn_graspnet.yaml,
# its checkpoint from `tz train tracker configs/train/gnn_graspnet.yaml`).
#   tz run configs/experiment/table1_gnn_graspnet.yaml ['splits=[seen]' ...]
include: [table1.yaml, ../tracker/gnn_graspnet.yaml]
experiment: table1_gnn_graspnet
