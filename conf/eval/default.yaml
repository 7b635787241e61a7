# Deterministic evaluation: 8 parallel episodes per seed from seed 10000 (training epochs use
# other seeds); uwmarl-eval runs 3 seeds, training evaluates the first.
defaults:
  - eval_schema
  - _self_
episodes: 8
seed: 10000
seeds: 3
max_steps: null
