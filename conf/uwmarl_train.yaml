# Root config of uwmarl-train: the shared root plus the run's own top-level keys.
defaults:
  - config           # recipe=scratch_v8: the from-scratch recipe of README's headline (with env=train)
  - _self_
resume: null      # PATH of a checkpoint.pt to continue from
