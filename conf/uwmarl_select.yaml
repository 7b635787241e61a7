# Root config of uwmarl-select: score every policy snapshot of a training run again on its own
# validation episodes (eval.episodes x eval.seeds from eval.seed) and keep the best as best.pt.
defaults:
  - config
  - _self_
run: null         # PATH of a training run folder with snapshots/ (train.snapshot_every=k)
select: null      # a train.select rule (track | safe_track); null: the run's own
first_epoch: 1    # only snapshots of this epoch and later
