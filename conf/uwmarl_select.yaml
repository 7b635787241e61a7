# Root config of uwmarl-select: score every policy snapshot of a training run again and keep the
# best as best.pt. validation=training: the run's own validation episodes (eval.episodes x
# eval.seeds from eval.seed); validation=suite: the suite scenarios below on their own streams.
defaults:
  - config
  - suite: validation
  - _self_
run: null         # PATH of a training run folder with snapshots/ (train.snapshot_every=k)
select: null      # a train.select rule (track | safe_track); null: the run's own
first_epoch: 1    # only snapshots of this epoch and later
validation: training  # training | suite (the `suite` scenarios on the `env` base, as uwmarl-eval)
