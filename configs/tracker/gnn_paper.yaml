# The gnn tracker at the paper's sizes (C = 256, 8 attention layers, 256 crop samples,
# a 12-layer temporal model, L = 5), for GPU users. It needs a checkpoint trained with
# these sizes: `tz train tracker configs/train/gnn_paper.yaml` writes it (34.5 M parameters, 138 MB, so
# under runs/, never committed). On 2 CPU cores it takes seconds per frame.
#   tz run configs/experiment/table1_paper.yaml ['splits=[seen]' ...]
include: [tracker:gnn]
tracker:
  checkpoint: runs/train_gnn_paper/gnn_paper.pt
  device: auto
  model:
    part_dim: 256
    model_dim: 256
    rounds: 4
    heads: 4
    crop_samples: 256
    temporal_dim: 512
    temporal_layers: 12
    temporal_heads: 8
    window: 5
