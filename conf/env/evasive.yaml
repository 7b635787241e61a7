# Training mode against an evasive target that flees the nearest AUV (and avoids obstacles).
defaults:
  - env_schema
  - train
  - _self_
target:
  motion: evasive
  speed_mps: 1.5
  flee_radius_m: 8.0
