# Root config shared by every uwmarl command. Each command reads the groups it needs.
defaults:
  - physics: sea50m
  - data: survey4km
  - field: default
  - localizer: cnn
  - env: paper
  - algorithm: masac
  - train: default
  - eval: default
  # a recipe (README "Stage 2b"): differences from Table I for env, algorithm and train, applied
  # after their groups; recipe=scratch_v8 is the from-scratch recipe of README's headline (with
  # env=train). The profile comes after it, so profile=quick shrinks a recipe's budgets too.
  - recipe: paper
  - profile: default
  - _self_

seed: 0
device: cpu

hydra:
  callbacks:
    sweep_summary:  # sweep_summary.json in the sweep folder; non-zero exit if a job failed
      _target_: uwmarl.cli._hydra.SweepSummary
  job:
    chdir: false
  run:
    dir: outputs/${hydra:job.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/multirun/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra:job.num}_${hydra:job.override_dirname}
