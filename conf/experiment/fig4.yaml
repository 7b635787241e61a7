# @package _global_
# Fig 4: CNN with batch sizes 1-4 at equal epochs. One optimiser step per 1-4 samples is slow on a
# CPU, so this ablation trains on a 5000-sample set with the paper's constant learning rate
# (Table I: 3e-4; the 3e-3 of the 256-sample recipe is for 64-256x fewer steps per epoch).
#   uwmarl-localize -m +experiment=fig4
data:
  n_train: 5000
  resample_positions: false   # one fixed 5000-sample set, as in the paper
  n_val: 2000                 # smaller held-out splits to match the small training set
  n_test: 2000
localizer:
  epochs: 20                  # equal epochs for every batch size, within a CPU budget
  lr: 3.0e-4                  # Table I (see above)
  lr_schedule: constant       # the paper's
  n_inversion: 0              # no gradient-inversion baseline: the sweep compares batch sizes
hydra:
  sweeper:
    params:
      localizer.batch_size: 1,2,3,4
