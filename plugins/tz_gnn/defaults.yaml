# Defaults of the gnn tracker (README.md beside this file lists every option; the rest keep
# their dataclass defaults, settings.py). The paper's sizes: configs/tracker/gnn_paper.yaml.
tracker:
  name: gnn
  pipeline: hybrid                     # hybrid: correspondence votes + ICP (default) | pick: the paper's best-matching detection
  checkpoint: checkpoints/gnn/gnn.pt   # repo-relative; "" = random weights (benchmarking only)
  device: cpu                          # cpu | cuda | auto
  refine: true                         # memory-augmented refinement
  global_features: true
  features: encoder                    # encoder (the tracker's own) | detector (its seed / global features; needs a checkpoint trained with them)
  lost_threshold: null                 # pick: a target whose best score is below this is lost (null: the checkpoint's)
  align_dist: 0.015                    # hybrid: ICP correspondence distance (m); 0 = the correspondence votes alone
  num_threads: 1                       # torch and open3d threads (1: bit-reproducible ICP); 0 = their defaults
