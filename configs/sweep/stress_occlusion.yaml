# Stress sweep: occlusion gaps: the objects holding targets leave the view for k frames (from frame 6) and come back.
# Each point is a split of moving_synth (3 sequences x 20 frames drawn from the same scenes,
# scenes_from: stress; stress_base is shared by the three stress sweeps); every tracker runs every point.
#   tz sweep configs/sweep/stress_occlusion.yaml   then   tz plot <the sweep folder it prints>
sweep: stress_occlusion
base: ../experiment/quickstart.yaml
overrides:
  - "splits=[stress_base,gap_2,gap_5,gap_10]"
  - "dataset.splits.stress_base={objects: seen, sequences: 3, frames: 20, scene_type: mixed, min_objects: 1, max_objects: 6, scenes_from: stress}"
  - "dataset.splits.gap_2={objects: seen, sequences: 3, frames: 20, scene_type: mixed, min_objects: 1, max_objects: 6, scenes_from: stress, occlusion_frames: 2}"
  - "dataset.splits.gap_5={objects: seen, sequences: 3, frames: 20, scene_type: mixed, min_objects: 1, max_objects: 6, scenes_from: stress, occlusion_frames: 5}"
  - "dataset.splits.gap_10={objects: seen, sequences: 3, frames: 20, scene_type: mixed, min_objects: 1, max_objects: 6, scenes_from: stress, occlusion_frames: 10}"
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
  gnn: []
