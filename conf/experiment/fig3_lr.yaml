# @package _global_
# Fig 3's learning-rate search: each model at five rates with the same short budget (6 epochs of
# the shared recipe: fresh positions, cosine decay), chosen on the validation split (the sweep's
# summary.md from uwmarl-localize-figures; the test split plays no part). The picks train the
# seeds of fig3_seeds (README Stage 1b); the models' defaults stay the shared 3e-3.
#   uwmarl-localize -m +experiment=fig3_lr
localizer:
  epochs: 6
  n_inversion: 0     # the search compares models, not the baselines of eq 15
  n_crlb: 0
  n_refine: 0
hydra:
  sweeper:
    params:
      localizer: cnn,elman,bp
      localizer.lr: 3e-4,1e-3,3e-3,1e-2,3e-2
