# Defaults of the tracker 'example' (every key is a field of its Config).
tracker:
  name: example
  max_jump_m: 0.02
