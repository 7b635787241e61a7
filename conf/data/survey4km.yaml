# The paper's 4000 m x 4000 m survey site with one line of 40 seafloor sensors along x (Sec V-B).
defaults:
  - data_schema
  - _self_
name: survey4km
site_m: [-2000.0, 2000.0, -2000.0, 2000.0]
n_lines: 1
sensors_per_line: 40
line_y_m: null
noise_eta: 0.1
noise_floor_v_per_m: 0.0
cell_m: 100.0        # 40 x 40 = 1600 label cells
sampling: uniform
n_train: 100000       # per epoch: fresh positions every epoch (resample_positions)
resample_positions: true
n_val: 10000
n_test: 10000
