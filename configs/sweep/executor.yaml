# Tables 3-4 analogue: every tracker on the same single-object (8) and multi-object (6)
# scenes, 3 episodes each by default (executor.episodes=10 for the paper's count).
# Each episode's motion comes from (seed, scene, episode), so the variants see the same motions.
# Objects under gravity on a moving tray, latency paid (executor.motion=physics, tick_mode=measured)
# by default; the easier set-up: tz sweep configs/sweep/executor.yaml executor.motion=held executor.tick_mode=fixed
sweep: executor
base: ../experiment/executor.yaml
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
  gnn: []
