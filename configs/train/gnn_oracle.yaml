# Fine-tune the shipped gnn checkpoint on the oracle's public detections (it READS GROUND TRUTH: the
# dataset's annotated grasps as posed in each frame, plugins/tz_oracle): the windows of moving_synth's
# training stream carry the oracle's clean detections instead of antipodal's, so the net learns the
# detections of configs/experiment/table1_public.yaml. The oracle gets each frame's truth the way the
# runner hands it (tracking_zoo.eval.runner.detector_call); the net sees only its detections, the truth
# stays in the labels and refinement targets. Follow-style windows, as the shipped checkpoint's last phase.
#   tz train tracker configs/train/gnn_oracle.yaml
include: [gnn.yaml]
train:
  out: checkpoints/gnn_oracle/gnn.pt
  work_dir: runs/train_gnn_oracle
  detector: {name: oracle, preset: clean, num_grasps: 1024, min_score: 0}  # table1_public's detector block
  init: checkpoints/gnn/gnn.pt   # its weights, 3751 steps, 2.70 h of training and phases carry over
  max_hours: 4.2                 # counts init's 2.70 h: about 1.5 h of fine-tuning here
