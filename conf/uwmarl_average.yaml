# Root config of uwmarl-average: the uniform weight average of a training run's policy snapshots
# (snapshots/epoch_<k>.pt, from train.snapshot_every=k) from first_epoch to last_epoch.
defaults:
  - config
  - _self_
run: null          # PATH of a training run folder with snapshots/
first_epoch: 1     # only snapshots of this epoch and later
last_epoch: null   # ... and of this epoch and earlier (null: all later ones)
