# MASAC (Sec IV-B, eqs 36-42): decentralised actors, one centralised twin critic per AUV.
# Every value is the schema default (uwmarl/rl/config.py): Table I's lr 3e-4, gamma 0.99, soft
# update 0.01, alpha 0.2 (fixed), buffer 5e4, batch 256, hidden 256; the rest is ours, see there.
defaults:
  - algorithm_schema
  - _self_
