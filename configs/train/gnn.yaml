# tz train tracker configs/train/gnn.yaml [train.steps=... train.device=cuda ...]
include: [../tracker/gnn.yaml]
train:
  out: checkpoints/gnn/gnn.pt
  work_dir: runs/train_gnn
  data: moving_synth      # its training stream + antipodal grasps (tz_gnn/stream_windows.py); own | own_antipodal: tz_gnn/synth.py
  augment: 0.0            # moving_synth: scale of the stream's augmentation (1 = the paper's ranges)
  stream_frames: 40       # moving_synth: frames per generated sequence; window gaps reach it
  # The shipped checkpoint: 1000 steps on `own`, 350 on `own_antipodal`, 1050 on `moving_synth`
  # (its manifest.json lists the phases).
  steps: 20000
  max_hours: 3.0          # stops and saves after this wall time
  lr: 0.001
  weight_decay: 0.0001
  targets: 30             # K
  grasps_per_frame: 256
  tau: 0.1
  beta: 1.0
  global_dropout: 0.25
  pose_dropout: 0.0       # share of windows trained without the pose code (for tracker.pose_code=false)
  refine_after: 300
  refine_gate: 0.05
  val_windows: 20
  val_every: 150
  save_every: 200
  log_every: 20
  seed: 0
  device: auto
  num_threads: 1
  resume: true
