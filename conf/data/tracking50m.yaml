# The 50 m x 50 m tracking site of Table I with 1 m cells (2500 classes). Pair it with the
# shallow-water earth model: `data=tracking50m physics=shallow20m` (experiment=tracking50m does).
defaults:
  - data_schema
  - _self_
name: tracking50m
site_m: [-25.0, 25.0, -25.0, 25.0]
n_lines: 1
sensors_per_line: 40
line_y_m: null
noise_eta: 0.1
noise_floor_v_per_m: 0.0
cell_m: 1.0
sampling: uniform
n_train: 100000
n_val: 10000
n_test: 10000
