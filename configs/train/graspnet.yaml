# tz train detector configs/train/graspnet.yaml [train.device=cuda train.max_hours=... ...]
# Builds the cached training set on first use (moving_synth scenes of the `train` objects with
# their dense labels), then trains; resumes from <out>/last.pt; touch <out>/STOP to stop cleanly.
include: [detector:graspnet]
train:
  out: checkpoints/graspnet
  data: graspnet_train/v1
  objects: train
  # The shipped checkpoint's last phase ran with these values (earlier phases: 150 scenes, 6 val
  # scenes, val_every 100; manifest.json lists them). A resumed run whose val frames differ
  # re-measures the shipped weights on them first.
  train_scenes: 400
  val_scenes: 30
  frames_per_scene: 3
  max_steps: 20000
  max_hours: 3.0
  batch_size: 2
  lr: 0.001
  lr_decay_steps: [2600, 3300]
  num_points: 8000
  val_every: 200
  val_frames: 60
  save_every: 50
  patience: 8
  device: auto
  threads: 1
  seed: 0
  rerun: true
  net:
    sa_npoints: [1024, 512, 256, 128]
    sa_nsamples: [16, 16, 8, 8]
    crop_nsample: 16
