# The main job (`make demo`): the three trackers on the quickstart data.
# The variants differ only in the tracker, so the detections are computed once
# (cached under $TRACKING_ZOO_DATA/detections/) and shared.
sweep: quickstart
base: ../experiment/quickstart.yaml
variants:
  nearest: [tracker.name=nearest]
  pose6d: [tracker.name=pose6d]
  gnn: []
