# Root config of uwmarl-eval: the shared root plus what to evaluate. `suite=default` runs the
# evaluation suite (every scenario of conf/suite/default.yaml) instead of the `env` episodes.
defaults:
  - config
  - suite: null
  - _self_
checkpoint: null  # PATH of a checkpoint.pt (policy=checkpoint)
checkpoints: null  # with suite=...: [PATH, PATH, ...], one per training seed (mean +- CI over seeds)
policy: checkpoint  # checkpoint | heuristic | random
actor: deployed  # deployed | learned: a checkpoint's deployed policy (with algorithm.actor_ema the weight average) or the actor its updates trained
