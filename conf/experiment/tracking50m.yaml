# @package _global_
# The localizer of the tracking stage: the 50 m x 50 m site of Table I in 20 m of water, 1 m cells.
#   uwmarl-localize +experiment=tracking50m
defaults:
  - override /data: tracking50m
  - override /physics: shallow20m
localizer:
  epochs: 15          # 2500 cells but a short range: converges sooner than the 4 km site
  head: dense         # the tracking-site recipe measured in README (separable: not measured here)
