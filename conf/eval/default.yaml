# Deterministic evaluation: 8 parallel episodes per seed from seed 10000 (training epochs use
# other seeds); uwmarl-eval runs 3 seeds, training evaluates the first. Every value is the schema
# default (EvalConfig in uwmarl/rl/config.py).
defaults:
  - eval_schema
  - _self_
