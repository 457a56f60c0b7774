# tz train tracker configs/train/gnn.yaml [train.steps=... train.device=cuda ...]
# Every train option and its default: plugins/tz_gnn/README.md (tz_gnn/settings.py TrainConfig).
# The shipped checkpoint: 1000 steps on `own`, 350 on `own_antipodal`, 1100 on `moving_synth`,
# then 1301 on `moving_synth` with follow-style windows at lr 5e-4 (its manifest.json lists the
# phases); 2.70 h in all on one CPU thread.
include: [tracker:gnn]
train:
  out: checkpoints/gnn/gnn.pt
  work_dir: runs/train_gnn
  data: moving_synth      # its training stream + antipodal grasps | own | own_antipodal (tz_gnn/synth.py)
  steps: 20000
  max_hours: 3.0          # stops and saves after this wall time (resumes from work_dir/last.pt)
  lr: 0.0005
  init: ""                # a shipped checkpoint to start from (its steps, wall time, phases carry over)
  device: auto
