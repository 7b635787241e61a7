# @package _global_
# The from-scratch MASAC recipe, second version (README "Stage 2b", "Obstacles nearest first and
# a fresh layout per epoch"): recipe=scratch plus the levers that measured better on the
# held-out suite. Direct actions, no scripted tracker anywhere. Each line is a difference from
# recipe=scratch:
defaults:
  - scratch
  - _self_
env:
  obs_mate_velocity: true     # team-mates' relative velocity (closing speed) in the observation
  obs_obstacles_sorted: true  # obstacle entries nearest first: one avoidance for every entry
  obstacle_layout: random     # a fresh obstacle layout every epoch: no layout to memorise
algorithm:
  share_actor_params: true    # one actor for the alike AUVs ...
  share_critic_params: true   # ... and one centralised critic, each AUV's (o, a) first
  fast_update: true           # the same update, faster
train:
  eval_every: 2               # validation episodes every 2 epochs (seeds 10000+, not the suite's)
  eval_seeds: 3
  select: safe_track          # deploy best.pt: track ratio - contacts - site exits on validation
