# The learned detector: GraspNet-baseline in pure PyTorch with the shipped checkpoint.
# CPU-sized defaults (sampled cloud, trained sample counts); on a GPU: device: cuda.
detector:
  name: graspnet
  num_grasps: 1024                             # M: seeds = grasps out
  min_score: 0.01                              # drops the grasps scored -1 below (0 keeps all); AP unchanged on val (research/studies/detector-min-score.md)
  checkpoint: checkpoints/graspnet/graspnet.pt # repo-relative
  device: cpu
  num_points: 8000           # the cloud is randomly subsampled to this many points
  sa1_npoint: 1024           # SA1 centres (raised to num_grasps when smaller)
  sa_nsamples: null          # null = the checkpoint's training values
  # samples per cylinder crop at inference (trained with 16). Chosen on val (detector_eval on
  # moving_synth val, 10 x 10 frames, step-3800 weights), AP0.8 at 16 / 24 / 32 / 48:
  # 0.303 / 0.325 / 0.357 / 0.371; 48 keeps M = 1024 near 220 ms/frame on 2 cores
  crop_nsample: 48
  remove_background: true
  collision_thresh: 0.01     # model-free collision filter (voxel 1 cm, approach 5 cm); <= 0 disables
  collision_voxel: 0.01
  approach_dist: 0.05
  drop_rejected: false       # false: rejected grasps stay last with score -1 (M grasps, features aligned)
  nms: false
  seed: 0
  threads: 0
