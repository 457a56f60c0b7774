# Reader for GraspNet-1Billion's on-disk layout (plugin graspnet1b). Point root at the
# folder holding scenes/, models/, grasp_label/ and collision_label/.
#   tz run configs/experiment/quickstart.yaml dataset.name=graspnet1b dataset.root=/data/graspnet splits=[seen]
dataset:
  name: graspnet1b
  root: ~/data/graspnet
  camera: realsense
  stride: 1
  frames: 40
  num_points: 20000
  num_references: 10
