# Smoke-test size of the default suite: every scenario, 2 short episodes, one layout.
defaults:
  - suite_schema
  - _self_
name: quick
episodes: 2
horizon: 20
n_layouts: 1
