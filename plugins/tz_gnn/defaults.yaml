# The gnn tracker's defaults are its Config dataclass (settings.py, TrackerConfig); this file only names
# the plugin for `include: [tracker:gnn]`. README.md beside it lists every option.
tracker:
  name: gnn
