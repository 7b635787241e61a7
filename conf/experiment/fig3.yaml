# @package _global_
# Fig 3: CNN vs Elman vs BP trained on the same data (4 km site, 100 m cells, 10 % noise).
#   uwmarl-localize -m +experiment=fig3
hydra:
  sweeper:
    params:
      localizer: cnn,elman,bp
