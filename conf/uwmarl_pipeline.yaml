# Root config of uwmarl-pipeline (the fusion algorithm, Algorithm 1): the shared root with the
# tracking-site localizer data (data=tracking50m, physics=shallow20m), the policy trained on the
# paper's training procedure (env=train), and the paper scenario (env/paper) for the fused
# evaluation. Budgets of the localizer run are pipeline.localizer_* (profile=quick shrinks them).
defaults:
  - pipeline: pipeline_schema
  - env@pipeline_eval_env: paper
  - config
  - suite: default
  - override recipe: scratch_v8
  - override data: tracking50m
  - override physics: shallow20m
  - override env: train
  - _self_
# the tracking-site localizer recipe measured in README (Stage 1b: dense softmax head)
localizer:
  head: dense
# beyond the paper (README "Extrapolated fixes"): between two fixes the base station broadcasts
# the last fix moved on at the last two fixes' velocity, in training and every fused evaluation
pipeline:
  predict: constant_velocity
