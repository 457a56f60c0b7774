# tz train detector configs/train/graspnet.yaml [train.device=cuda train.max_hours=... ...]
# Builds the cached training set on first use (moving_synth scenes of the `train` objects with
# their dense labels), then trains; resumes from <out>/last.pt; touch <out>/STOP to stop cleanly.
include: [../detector/graspnet.yaml]
train:
  out: checkpoints/graspnet
  data: graspnet_train/v1
  objects: train
  train_scenes: 120
  val_scenes: 8
  frames_per_scene: 4
  max_steps: 20000
  max_hours: 2.5
  batch_size: 2
  lr: 0.001
  lr_decay_steps: [8000, 12000, 16000]
  num_points: 8000
  val_every: 250
  val_frames: 32
  save_every: 50
  patience: 6
  device: auto
  threads: 1
  seed: 0
  rerun: true
  net:
    sa_npoints: [1024, 512, 256, 128]
    sa_nsamples: [16, 16, 8, 8]
    crop_nsample: 16
