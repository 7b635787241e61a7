# @package _global_
# The from-scratch MASAC recipe (README "Stage 2b"), on the paper's training procedure (env=train:
# random start point and target, random waypoints, respawn on approach). Direct actions, no
# scripted tracker anywhere. Each line is a difference from Table I / the schema defaults:
env:
  obs_near_m: 4.0             # resolve the last metres before a contact (1 m = 0.04 otherwise)
  capture_hold_steps: 10      # respawn after 2 s within range: training also sees following
  reward:
    variant: indicator        # eqs 21-22 without their constant per-step offsets
    exploration_scale: 200.0  # eq 23 at 200 instead of 2: a signal the critic can see
    collision_scale: 2000.0   # eq 21 at 2000: crowding the target must not pay
algorithm:
  reward_scale: 1.0e-3        # rewards O(1) per step, Q O(10-100)
  alpha_auto: true            # tune alpha to the target entropy (Table I's 0.2 is far too large)
  updates_per_frame: 0.12     # ~48k gradient updates in 100 epochs
train:
  num_envs: 8                 # an epoch = 8 x 500 = 4000 frames, 100 epochs = 400k frames
  eval_every: 10
