# @package _global_
# Fig 3 over three training seeds (weight initialisation and batch order; the data streams are
# data.seed's, so every run sees the same positions, noise and test split), each model at its
# searched learning rate (conf/localizer/*.yaml), 20 epochs to fit one CPU sitting. The sweep's
# summary.md (uwmarl-localize-figures) gives every seed and the mean +- 95 % CI.
#   uwmarl-localize -m +experiment=fig3_seeds
localizer:
  epochs: 20
  n_inversion: 0
hydra:
  sweeper:
    params:
      localizer: cnn,elman,bp
      seed: 0,1,2
