# Air / seawater / seabed, 50 m of water (the survey site). Values typical of a shelf sea.
defaults:
  - physics_schema
  - _self_
freq_hz: 5.0
depth_m: [0.0, 50.0]
conductivity_s_per_m: [1.0e-8, 3.33, 1.0]   # air 1e8 Ohm m, sea 0.3 Ohm m, seabed 1 Ohm m
moment_am: 1.0
heading_rad: 0.0
source_depth_m: 5.0
