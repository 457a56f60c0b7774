# Train the gnn tracker at the paper's sizes (configs/tracker/gnn_paper.yaml), for a GPU:
#   tz train tracker configs/train/gnn_paper.yaml [train.device=cuda train.max_hours=...]
# The recipe is the CPU default's (configs/train/gnn.yaml) but for the sizes, where it writes,
# and a longer time limit; the checkpoint (34.5 M parameters, 138 MB) goes under runs/, never into git.
include: [gnn.yaml, ../tracker/gnn_paper.yaml]
train:
  out: runs/train_gnn_paper/gnn_paper.pt
  work_dir: runs/train_gnn_paper/work
  max_hours: 24.0
  device: auto
