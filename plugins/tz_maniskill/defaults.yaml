# The `maniskill` executor: a Panda with a wrist camera grasping moving objects in
# ManiSkill 3 / SAPIEN 3 on the CPU (every option: plugins/tz_maniskill/__init__.py).
executor:
  name: maniskill
  episodes: 3              # per scene; the paper ran 10 (executor.episodes=10)
  scenes: all              # single (one object per scene) | multi (three similar or identical) | all
  objects: seen            # tracking_zoo.objects.library set; "primitives" for trimesh stand-ins
  num_single: 8            # Table 3 analogue: 8 single-object scenes
  num_multi: 6             # Table 4 analogue: 6 multi-object scenes
  max_speed_mps: 0.10      # object speed limit (10 cm/s)
  max_yaw_rate_dps: 45.0   # object yaw-rate limit (45 deg/s)
  motion: physics          # physics (objects under gravity on a moving tray, friction carries them) | held (driven, gravity off)
  tray_friction: 0.6       # physics: friction coefficient of the tray's surface
  tick_mode: measured      # measured (a command acts for detect + track's wall time) | fixed (tick_s per perception)
  tick_s: 0.1              # fixed tick (the paper's 10 Hz)
  latency_clock: wall      # measured: wall (perf_counter) | cpu (process time; on a loaded machine wall time overstates latency)
  pregrasp_back_m: 0.02    # pre-grasp: 2 cm back along the approach axis
  exec_xy_m: 0.01          # execute when XY < 1 cm,
  exec_dist_m: 0.04        #   3D < 4 cm,
  exec_rot_deg: 15.0       #   and rotation < 15 deg, together
  lift_m: 0.10             # success: the target object 10 cm up,
  hold_s: 1.0              #   held for 1 s
  max_tracking_s: 15.0     # timeout of the tracking phase (simulated seconds)
  record: true             # per-episode rerun recordings under recordings/
  pictures: true           # per-episode wrist-camera strips episodes/<n>.png (detection, pre-grasp, close, lift)
