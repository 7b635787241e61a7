# Root config of uwmarl-train-figures: which run folders to read.
defaults:
  - config
  - _self_
runs: null        # PATH of a sweep folder (or one run); every run's history.json under it is read
last_epochs: 50   # Fig 7 window (the paper's 50)
