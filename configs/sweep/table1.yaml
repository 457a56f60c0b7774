# The paper's Table 1 analogue on seen / similar / novel: the baselines, the gnn tracker's default
# (hybrid) pipeline with its ablations, and the paper's own pipeline (each target's best-matching
# detection, refined; no ICP) with and without refinement.
sweep: table1
base: ../experiment/table1.yaml
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
  gnn_no_refine: [tracker.refine=false]
  gnn_m512: [detector.num_grasps=512]
  gnn_m1024: [detector.num_grasps=1024]
  gnn_m2048: [detector.num_grasps=2048]
  paper_pick: [tracker.pipeline=pick]
  paper_pick_no_refine: [tracker.pipeline=pick, tracker.refine=false]
