# The paper's Table 1 analogue on seen / similar / novel: the baselines, the gnn tracker's default
# (hybrid) pipeline with its ablations, and the paper's own pipeline (each target's best-matching
# detection, refined; no ICP) with and without refinement. Each runs at its best measured
# configuration: the paper's pipeline on graspnet's frozen features (research/studies/gnn-frozen-features.md),
# its pose code placed at each target's last output and never lost, refined by the geometric refiner
# (research/studies/gnn-geometric-refiner.md: on contact_graspnet's features, full splits, +0.34 / +0.34 / +0.39 MGTA
# over no refinement).
sweep: table1
base: ../experiment/table1.yaml
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
  gnn_no_refine: [tracker.refine=false]
  gnn_m512: [detector.num_grasps=512]
  gnn_m1024: [detector.num_grasps=1024]
  gnn_m2048: [detector.num_grasps=2048]
  paper_pick: [tracker.pipeline=pick, tracker.pick.match_to=follow, tracker.pick.lost_threshold=-1.0e9,
               tracker.refiner.kind=geometry, tracker.checkpoint=checkpoints/gnn_graspnet/gnn.pt,
               tracker.inputs.features=detector, tracker.model.detector_feature_dim=256]
  paper_pick_no_refine: [tracker.pipeline=pick, tracker.pick.match_to=follow, tracker.pick.lost_threshold=-1.0e9,
                         tracker.refine=false, tracker.checkpoint=checkpoints/gnn_graspnet/gnn.pt,
                         tracker.inputs.features=detector, tracker.model.detector_feature_dim=256]
