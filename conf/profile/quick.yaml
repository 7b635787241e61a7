# @package _global_
# Small budgets for smoke runs and CI; every stage command accepts it.
field:
  n_sources: 41
