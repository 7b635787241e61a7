# Root config of uwmarl-localize-figures: uwmarl-localize with mode=figures (`runs=DIR`).
defaults:
  - uwmarl_localize
  - _self_
mode: figures
