# The closed loop with the two detectors the executor is measured on: every tracker with
# contact_graspnet (512 samples and grasps, torch: 0.16-0.24 s of CPU a perception on one thread in
# the current tables, 0.35-0.43 s on an earlier machine; 384 or 256 samples cost 0.68 / 0.49 of that
# but lose the target at a fixed tick, 4 and 6 of 14 lifted against 10, and the ONNX backend saves
# nothing measurable in the loop: research/studies/executor-failures.md, "Cheaper contact_graspnet
# perceptions") and with antipodal, on the scenes and motions of executor.yaml (each episode's motion
# comes from (seed, scene, episode), so all six variants see the same ones). The contact_graspnet
# variants come first so that, on the Ray backend (one variant per core), the longest start first.
#   tz sweep configs/sweep/executor_detectors.yaml executor.episodes=5 executor.latency_clock=cpu sweep.backend=ray
sweep: executor_detectors
base: ../experiment/executor.yaml
variants:
  cgn_nearest: [detector.name=contact_graspnet, detector.num_samples=512, detector.num_grasps=512, tracker.name=nearest]
  cgn_pose6d: [detector.name=contact_graspnet, detector.num_samples=512, detector.num_grasps=512, tracker.name=pose6d]
  cgn_gnn: [detector.name=contact_graspnet, detector.num_samples=512, detector.num_grasps=512]
  antipodal_nearest: [tracker.name=nearest]
  antipodal_pose6d: [tracker.name=pose6d]
  antipodal_gnn: []
