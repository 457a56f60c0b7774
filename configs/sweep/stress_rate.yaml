# Stress sweep: the camera rate: time between frames 100 ms (10 fps, the benchmark's) to 800 ms.
# Each point is a split of moving_synth (3 sequences x 20 frames drawn from the same scenes,
# scenes_from: stress; stress_base is shared by the three stress sweeps); every tracker runs every point.
#   tz sweep configs/sweep/stress_rate.yaml   then   tz plot <the sweep folder it prints>
sweep: stress_rate
base: ../experiment/quickstart.yaml
overrides:
  - "splits=[stress_base,dt_200ms,dt_400ms,dt_800ms]"
  - "dataset.splits.stress_base={objects: seen, sequences: 3, frames: 20, scene_type: mixed, min_objects: 1, max_objects: 6, scenes_from: stress}"
  - "dataset.splits.dt_200ms={objects: seen, sequences: 3, frames: 20, scene_type: mixed, min_objects: 1, max_objects: 6, scenes_from: stress, fps: 5.0}"
  - "dataset.splits.dt_400ms={objects: seen, sequences: 3, frames: 20, scene_type: mixed, min_objects: 1, max_objects: 6, scenes_from: stress, fps: 2.5}"
  - "dataset.splits.dt_800ms={objects: seen, sequences: 3, frames: 20, scene_type: mixed, min_objects: 1, max_objects: 6, scenes_from: stress, fps: 1.25}"
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
  gnn: []
