# @package _global_
# Small budgets for smoke runs and CI; every stage command accepts it.
field:
  n_sources: 41
data:
  n_train: 2000
  n_val: 500
  n_test: 500
localizer:
  epochs: 2
  n_inversion: 20
  n_crlb: 100
env:
  max_steps: 100
algorithm:
  buffer_size: 5000
  batch_size: 64
  warmup_frames: 100
  updates_per_frame: 0.05
  hidden: 64
train:
  epochs: 2
  num_envs: 4
  steps_per_epoch: 50
  steps_per_batch: 25
  eval_every: 1
  figure_every: 1
  average_from: null   # a recipe's averaging window (epochs 100-150) lies past these 2 epochs
  progress: false
eval:
  episodes: 2
pipeline:
  suite_episodes: 2
  suite_horizon: 50
  localizer_epochs: 2
  localizer_n_train: 2000
