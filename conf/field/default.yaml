defaults:
  - field_schema
  - _self_
n_sources: 401
plot: true
