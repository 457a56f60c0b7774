# Public detections from the ground truth (plugin tz_oracle; it READS GROUND TRUTH, for comparing
# trackers apart from detectors). Null options take the preset's value (the presets file below).
detector:
  name: oracle
  num_grasps: 1024        # M: at most this many per frame (a random subset when more)
  preset: clean           # clean: dense labels, small noise | realistic: contact_graspnet's recall, false positives, noise on val
  presets: plugins/tz_oracle/presets.yaml  # each preset's values (its contents key the detection cache)
  per_object: null        # density: grasps drawn per object among its visible labels (0 = all)
  recall: null            # share of the drawn grasps kept (each dropped at random)
  false_positives: null   # share of the output that is false: other objects' labels, or on the table
  table_share: null       # of the false positives, the share on the table (the rest: other objects' labels)
  noise_t: null           # RMS translation error added to every grasp (m)
  noise_deg: null         # RMS rotation error added to every grasp (deg)
  visible_dist: 0.005     # a contact is visible within this of an observed point of its object (m); 0 = no filter
  max_mu: 0.0             # labels with mu <= max_mu (0: every force-closure label)
  annotation_points: 300  # the label lattice: the dataset's (moving_synth's annotation_points / annotation_views)
  annotation_views: 300
  seed: 0
