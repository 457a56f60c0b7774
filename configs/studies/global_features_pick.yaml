# Do global features help the paper's pick pipeline (best-matching detection, no follow, no ICP) on identical objects? (tz sweep configs/studies/global_features_pick.yaml)
sweep: global_features_pick
base: ../experiment/global_features.yaml
variants:
  pick: [tracker.follow=false, tracker.output=pick, tracker.align_dist=0, tracker.lost_threshold=null, eval.record=false]
  pick_no_global: [tracker.follow=false, tracker.output=pick, tracker.align_dist=0, tracker.lost_threshold=null, tracker.global_features=false, eval.record=false]
