# @package _global_
# Sensor-layout ablation: 1, 2 or 4 lines of 40 sensors parallel to x (evenly spaced in y).
#   uwmarl-localize -m +experiment=layout
hydra:
  sweeper:
    params:
      data.n_lines: 1,2,4
