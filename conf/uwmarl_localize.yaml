# Root config of uwmarl-localize. `mode`, `checkpoint` and `runs` are short for the localizer's
# keys (`uwmarl-localize mode=eval checkpoint=PATH`); `localizer.mode=...` works as well.
defaults:
  - config
  - _self_
mode: train        # train | eval (needs checkpoint=PATH) | figures (needs runs=DIR)
checkpoint: null   # a run's checkpoints/best.pt, for mode=eval
runs: null         # a run or multirun folder, for mode=figures
localizer:
  mode: ${mode}
  checkpoint: ${checkpoint}
  runs: ${runs}
