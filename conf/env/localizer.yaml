# The paper scenario with the target position from the localization stage: the shaft-rate field at
# 40 seafloor sensors (4 lines x 10) of the 20 m deep tracking site, eq 16 noise, an estimator,
# refreshed every 10 steps (2 s).
defaults:
  - env_schema
  - paper
  - _self_
source:
  kind: localizer
  localizer:
    physics:
      freq_hz: 5.0
      depth_m: [0.0, 20.0]
      conductivity_s_per_m: [1.0e-8, 3.33, 1.0]
      moment_am: 1.0
      heading_rad: 0.0
      source_depth_m: 5.0
    n_lines: 4
    sensors_per_line: 10
    noise_eta: 0.1
    refresh_every: 10
    estimator: grid_match
    checkpoint: null
    grid_step_m: 1.0
