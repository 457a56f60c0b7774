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
  # published: 17 sequences of 7 views (1+15k .. 7+15k) per scene, as the published results are
  # scored; scenes: one sequence per scene of `frames` views from `start` every `stride`
  layout: published
  references: published   # the published reference recipe; labels: mu <= 0.4, present, spread over objects
