# Global features in the paper's pipeline: each target takes its best-matching detection (no follow,
# no transfer, no ICP), every pick is output (the checkpoint's lost threshold). Identical objects.
sweep: global_features_pick
base: ../experiment/global_features.yaml
variants:
  pick: [tracker.follow=false, tracker.output=pick, tracker.align_dist=0, tracker.lost_threshold=null, eval.record=false]
  pick_no_global: [tracker.follow=false, tracker.output=pick, tracker.align_dist=0, tracker.lost_threshold=null, tracker.global_features=false, eval.record=false]
