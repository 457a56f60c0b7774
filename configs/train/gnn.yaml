# tz train tracker configs/train/gnn.yaml [train.steps=... train.device=cuda ...]
include: [../tracker/gnn.yaml]
train:
  out: checkpoints/gnn/gnn.pt
  work_dir: runs/train_gnn
  data: moving_synth      # its training stream + antipodal grasps (tz_gnn/stream_windows.py); own | own_antipodal: tz_gnn/synth.py
  augment: 0.0            # moving_synth: scale of the stream's augmentation (1 = the paper's ranges)
  stream_frames: 40       # moving_synth: frames per generated sequence; window gaps reach it
  # The shipped checkpoint: 1000 steps on `own`, 350 on `own_antipodal`, 1100 on `moving_synth`,
  # then 1301 on `moving_synth` with follow-style windows at lr 5e-4 (this file's values; its
  # manifest.json lists the phases). 2.70 h in all on one CPU thread.
  steps: 20000
  max_hours: 3.0          # stops and saves after this wall time
  lr: 0.0005
  weight_decay: 0.0001
  targets: 30             # K
  grasps_per_frame: 256
  tau: 0.1
  beta: 1.0
  global_dropout: 0.25
  pose_dropout: 0.0       # share of windows trained without the pose code (for tracker.pose_code=false)
  follow_noise_t: 0.02    # m; the reference side placed as tracker.follow would, off by about this much
  follow_noise_deg: 15.0  # deg; and this much rotation, one random error per object (0 and 0: plain windows)
  refine_after: 300
  refine_gate: 0.05
  refine_input: pick      # pick (the top-1 matches) | noisy_truth (the true pose off by refine_noise_t m / _deg deg)
  refine_noise_t: 0.01
  refine_noise_deg: 10.0
  refine_only: false      # true: only the refiner's weights move
  init: ""                # a shipped checkpoint to start from (its steps, wall time, phases carry over)
  val_windows: 20
  val_every: 150
  save_every: 200
  log_every: 20
  seed: 0
  device: auto
  num_threads: 1
  resume: true
