# The paper's Table 1 analogue on seen / similar / novel.
sweep: table1
base: ../experiment/table1.yaml
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
  gnn_no_refine: [tracker.refine=false]
  gnn_m512: [detector.num_grasps=512]
  gnn_m1024: [detector.num_grasps=1024]
  gnn_m2048: [detector.num_grasps=2048]
