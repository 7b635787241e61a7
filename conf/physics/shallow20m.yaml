# Shallow water (20 m) for the 50 m x 50 m tracking site of Table I.
defaults:
  - physics_schema
  - _self_
freq_hz: 5.0
depth_m: [0.0, 20.0]
conductivity_s_per_m: [1.0e-8, 3.33, 1.0]
moment_am: 1.0
heading_rad: 0.0
source_depth_m: 5.0
