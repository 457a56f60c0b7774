# The synthetic moving-object benchmark (plugin moving_synth; format: docs/data-format.md).
#   tz data generate dataset:moving_synth [splits=[seen]] [dataset.splits.seen.sequences=5]
# A split can take its objects from a folder of meshes in metres:
#   dataset.splits.seen.objects=/path/to/meshes
# Data is cached under $TRACKING_ZOO_DATA/moving_synth/<split>-<config-hash>/.
dataset:
  name: moving_synth
  seed: 0
  width: 640
  height: 360
  fov_deg: 70.0
  fps: 10.0
  num_points: 20000
  num_references: 10
  reference_max_mu: 0.4
  workspace_xy: 0.32   # crop box half-width (m, world frame)
  workspace_z: 0.35
  splits:
    quickstart: {objects: seen, sequences: 3, frames: 12, scene_type: mixed, min_objects: 3, max_objects: 5}
    val: {objects: seen, sequences: 10, frames: 40, scene_type: mixed, min_objects: 1, max_objects: 6}
    seen: {objects: seen, sequences: 20, frames: 40, scene_type: mixed, min_objects: 1, max_objects: 6}
    similar: {objects: similar, sequences: 20, frames: 40, scene_type: mixed, min_objects: 1, max_objects: 6}
    novel: {objects: novel, sequences: 20, frames: 40, scene_type: mixed, min_objects: 1, max_objects: 6}
    identical: {objects: seen, sequences: 20, frames: 40, scene_type: identical, min_objects: 2, max_objects: 4}
