# The paper scenario with the target position from the localization stage: the shaft-rate field at
# the seafloor sensors of the 20 m deep tracking site (one line of 40 along x, the layout of
# `data=tracking50m`), eq 16 noise, an estimator, refreshed every step (0.2 s).
# A localizer trained with `uwmarl-localize +experiment=tracking50m` plugs in as
#   env=localizer env.source.localizer.estimator=trained env.source.localizer.checkpoint=PATH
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
    n_lines: 1
    sensors_per_line: 40
    noise_eta: 0.1
    refresh_every: 1
    estimator: grid_match
    checkpoint: null
    grid_step_m: 1.0
