# The paper scenario with the target position from the localization stage: the shaft-rate field at
# the seafloor sensors of the 20 m deep tracking site (one line of 40 along x, the layout of
# `data=tracking50m`), eq 16 noise, an estimator, refreshed every step (0.2 s): the defaults of
# env.source.localizer (uwmarl/envs/config.py).
# A localizer trained with `uwmarl-localize +experiment=tracking50m` plugs in as
#   env=localizer env.source.localizer.estimator=trained env.source.localizer.checkpoint=PATH
defaults:
  - env_schema
  - paper
  - _self_
source:
  kind: localizer        # the estimate instead of the true position
