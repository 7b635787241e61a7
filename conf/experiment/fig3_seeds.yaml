# @package _global_
# Fig 3 over three training seeds (weight initialisation and batch order; the data streams are
# data.seed's, so every run sees the same positions, noise and test split), 15 epochs to fit one
# CPU sitting. Run once per model at the learning rate the search (fig3_lr) picked for it, into
# one folder; its summary.md (uwmarl-localize-figures) gives every seed and the mean +- 95 % CI:
#   uwmarl-localize -m +experiment=fig3_seeds localizer=cnn localizer.lr=<pick> hydra.sweep.dir=<dir>
localizer:
  epochs: 15
  n_inversion: 0
hydra:
  sweeper:
    params:
      seed: 0,1,2
