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
