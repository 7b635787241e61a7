# @package _global_
# The from-scratch MASAC recipe, seventh version (README "Stage 2b", "A longer weight average on
# recipe=scratch_v5"): recipe=scratch_v5 (not the untaken scratch_v6) deploying a weight average
# of the actor over about ten epochs, trained 150 epochs, the last checkpoint deployed. The
# learned actor trains bit for bit as with recipe=scratch_v5; only what is deployed differs.
# Direct actions, no scripted tracker anywhere; every algorithm runs it (PPO averages its actor
# after each minibatch update). Each line is a difference from recipe=scratch_v5:
defaults:
  - scratch_v5
  - _self_
algorithm:
  actor_ema: 1.0e-4           # deploy theta_avg <- theta_avg + 1e-4 (theta - theta_avg) per update
train:
  epochs: 150                 # 600k frames, ~144k updates (scratch_v5: 100 epochs)
  select: null                # deploy the last average (validation picked epochs 102, 148, 116 of 150)
  snapshot_every: 25          # snapshots/epoch_XXXX.pt every 25 epochs, for the suite over time
