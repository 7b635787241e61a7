# @package _global_
# Fig 5: CNN at noise levels 0 %, 10 %, 20 %, 30 % (eq 16).
#   uwmarl-localize -m +experiment=fig5
hydra:
  sweeper:
    params:
      data.noise_eta: 0.0,0.1,0.2,0.3
