# tz train tracker configs/train/gnn.yaml [train.steps=... train.device=cuda ...]
include: [../tracker/gnn.yaml]
train:
  out: checkpoints/gnn/gnn.pt
  work_dir: runs/train_gnn
  data: own               # the plugin's own window generator (tz_gnn/synth.py)
  steps: 20000
  max_hours: 3.0          # stops and saves after this wall time
  lr: 0.001
  weight_decay: 0.0001
  targets: 30             # K
  grasps_per_frame: 256
  tau: 0.1
  beta: 1.0
  global_dropout: 0.25
  refine_after: 300
  refine_gate: 0.05
  val_windows: 40
  val_every: 500
  save_every: 200
  log_every: 20
  seed: 0
  device: auto
  num_threads: 1
  resume: true
