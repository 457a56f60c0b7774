# Stress sweep: the objects' speed scale (1 = the benchmark's 0.05-0.3 m/s, 20-90 deg/s).
# Each point is a split of moving_synth (3 sequences x 20 frames drawn from the same scenes,
# scenes_from: stress; stress_base is shared by the three stress sweeps); every tracker runs every point.
#   tz sweep configs/sweep/stress_speed.yaml   then   tz plot <the sweep folder it prints>
sweep: stress_speed
base: ../experiment/quickstart.yaml
overrides:
  - "splits=[stress_base,speed_x2,speed_x3,speed_x4]"
  - "dataset.splits.stress_base={objects: seen, sequences: 3, frames: 20, scene_type: mixed, min_objects: 1, max_objects: 6, scenes_from: stress}"
  - "dataset.splits.speed_x2={objects: seen, sequences: 3, frames: 20, scene_type: mixed, min_objects: 1, max_objects: 6, scenes_from: stress, speed_scale: 2.0}"
  - "dataset.splits.speed_x3={objects: seen, sequences: 3, frames: 20, scene_type: mixed, min_objects: 1, max_objects: 6, scenes_from: stress, speed_scale: 3.0}"
  - "dataset.splits.speed_x4={objects: seen, sequences: 3, frames: 20, scene_type: mixed, min_objects: 1, max_objects: 6, scenes_from: stress, speed_scale: 4.0}"
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
  gnn: []
