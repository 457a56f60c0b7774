# The gnn tracker on graspnet's frozen features (configs/experiment/table1_gnn_graspnet.yaml) on
# Table 1's splits, for what its learned parts add (refine off where named as in
# configs/sweep/gnn_parts.yaml): gnn / align_only, the learned correspondences over ICP alone;
# gnn_no_reacquire, without re-acquisition from the best-matching detections;
# gnn_no_align, the correspondence votes alone; paper_pick / paper_pick_no_refine, the paper's
# pipeline with and without refinement, at the lost threshold chosen on val, and *_all, never lost,
# where the network decides every output; gnn_m512 / gnn_m1024 / gnn_m2048, the number of detections M.
sweep: gnn_graspnet
base: ../../configs/experiment/table1_gnn_graspnet.yaml
variants:
  gnn: [tracker.refine=false]
  gnn_no_align: [tracker.refine=false, tracker.hybrid.align.dist=0.0]
  gnn_no_reacquire: [tracker.refine=false, tracker.hybrid.reacquire.detections=0]
  align_only: [tracker.refine=false, tracker.hybrid.votes.min_inliers=1000000, tracker.hybrid.reacquire.detections=0]
  paper_pick: [tracker.pipeline=pick]
  paper_pick_no_refine: [tracker.pipeline=pick, tracker.refine=false]
  paper_pick_all: [tracker.pipeline=pick, tracker.pick.lost_threshold=-1.0e9]
  paper_pick_all_no_refine: [tracker.pipeline=pick, tracker.pick.lost_threshold=-1.0e9, tracker.refine=false]
  gnn_m512: [detector.num_grasps=512]
  gnn_m1024: [detector.num_grasps=1024]
  gnn_m2048: [detector.num_grasps=2048]
