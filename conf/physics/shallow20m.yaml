# Shallow water (20 m) for the 50 m x 50 m tracking site of Table I; otherwise as sea50m.
defaults:
  - physics_schema
  - _self_
depth_m: [0.0, 20.0]     # 20 m of water at the tracking site
