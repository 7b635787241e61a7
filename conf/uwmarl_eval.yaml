# Root config of uwmarl-eval: the shared root plus what to evaluate.
defaults:
  - config
  - _self_
checkpoint: null  # PATH of a checkpoint.pt (policy=checkpoint)
policy: checkpoint  # checkpoint | heuristic | random
