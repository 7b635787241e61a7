# @package _global_
# The from-scratch MASAC recipe, fifth version (README "Stage 2b", "Each actor on its own
# critic"): recipe=scratch_v4 with actor i trained on its own centralised critic Q_i alone
# (eq 42 as written), its team-mates' sampled actions constants in Q_i. Direct actions, no
# scripted tracker anywhere. Decentralised critics (isac, sac) and PPO train exactly as with
# recipe=scratch_v4. Each line is a difference from recipe=scratch_v4:
defaults:
  - scratch_v4
  - _self_
algorithm:
  actor_own_critic: true      # no team-mate's critic pulls on a_i (SACLoss averages over AUVs)
