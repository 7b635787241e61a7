# @package _global_
# The from-scratch MASAC recipe, ninth version (README "Stage 2b", "The same training, faster"):
# recipe=scratch_v8 with both twin critics evaluated in one batched call of the stacked networks
# (algorithm.fused_critics: the same losses to float rounding, not bit for bit) and without the
# in-training validation episodes (under scratch_v8 they only draw curves: its deployed policy
# is a fixed average of snapshots). Direct actions, no scripted tracker anywhere. Each line is a
# difference from recipe=scratch_v8:
defaults:
  - scratch_v8
  - _self_
algorithm:
  fused_critics: true         # SACLoss's twin critics in one batched product per layer
train:
  eval_every: 0               # no validation episodes (train.eval_every=2 draws the curves again)
