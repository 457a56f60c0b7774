# A detector against the true object meshes, graspnetAPI-style: AP at mu 0.4 and 0.8
# (precision@k averaged over k = 1..50 after NMS), per split.
#   tz run configs/experiment/detector_eval.yaml [detector=...] [splits=[seen]]
# Each frame's detections are judged on their own poses (contacts, antipodal test, collision
# with every object and the table); nothing is looked up in the labels.
include: [dataset:moving_synth, detector:antipodal]
experiment: detector_eval
mode: detector_eval
seed: 0
splits: [seen, similar, novel]
dataset:
  splits:
    # a sample of each split: enough frames for stable AP, minutes on 2 cores
    seen: {sequences: 10, frames: 10}
    similar: {sequences: 10, frames: 10}
    novel: {sequences: 10, frames: 10}
