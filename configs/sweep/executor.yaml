# Tables 3-4 analogue: every tracker on the same single-object (8) and multi-object (6)
# scenes, 3 episodes each by default (executor.episodes=10 for the paper's count).
# Each episode's motion comes from (seed, scene, episode), so the variants see the same motions.
sweep: executor
base: ../experiment/executor.yaml
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
  gnn: []
