# Root config of uwmarl-train-figures: which run folders to read.
defaults:
  - config
  - _self_
runs: null        # PATH of a sweep folder (or one run); every run's history.json under it is read
epochs: null      # N: every run over its first N epochs (one budget); null: each run as long as it is
last_epochs: 50   # Fig 7 window (the paper's 50)
suites: []        # uwmarl-eval suite=... checkpoints=[...] folders: suite rows against training budget
reference: null   # a uwmarl-eval suite=... policy=heuristic folder: the floors' reference policy
floor_margin: 0.02  # floor = reference track ratio - this, on every scenario
max_contacts: 0.05  # floor on contacts per episode
