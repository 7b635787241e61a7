# @package _global_
# The from-scratch MASAC recipe, third version (README "Stage 2b", "Narrower networks, more
# updates"): recipe=scratch_v2 with networks half as wide and twice the updates per frame, the
# same wall time (the narrower update is ~1.8x faster: benchmarks/bench_train.py --hidden 128).
# Direct actions, no scripted tracker anywhere. Each line is a difference from recipe=scratch_v2:
defaults:
  - scratch_v2
  - _self_
algorithm:
  hidden: 128                 # 128 units per hidden layer (was 256): the update ~1.8x faster ...
  updates_per_frame: 0.24     # ... spent on twice the updates: ~96k in 100 epochs (was ~48k)
