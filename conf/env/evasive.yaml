# Training mode against an evasive target that flees the nearest AUV (and avoids obstacles).
defaults:
  - env_schema
  - train
  - _self_
target:
  motion: evasive        # flees the nearest AUV within target.flee_radius_m
  speed_mps: 1.5         # faster than the 1 m/s loop, as in the suite's evasive scenario
