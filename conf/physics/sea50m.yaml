# Air / seawater / seabed, 50 m of water (the survey site), values typical of a shelf sea: air
# 1e8 Ohm m, sea 0.3 Ohm m, seabed 1 Ohm m, 5 Hz. Every value is the schema default (PhysicsConfig
# in uwmarl/config.py).
defaults:
  - physics_schema
  - _self_
