# Root config of uwmarl-train: the shared root plus the run's own top-level keys.
defaults:
  - config
  - _self_
resume: null      # PATH of a checkpoint.pt to continue from
