# Closed-loop grasping of moving objects (the paper's section 5.4, Tables 3-4 analogue):
# the antipodal detector, a tracker, the maniskill executor.
#   tz run configs/experiment/executor.yaml [tracker.name=nearest executor.episodes=10 executor.motion=held executor.tick_mode=fixed]
include: [tracker:gnn, executor:maniskill]
experiment: executor
mode: executor
seed: 0
# Deeper fingers (3 cm, within graspnet's 1-4 cm depths) hold the Panda's grasps better than the 2 cm default.
detector: {name: antipodal, num_grasps: 1024, depth: 0.03, min_score: 0}  # as measured: every grasp
