# @package _global_
# The from-scratch MASAC recipe, sixth version (README "Wider safety margins"): recipe=scratch_v5
# with the graded proximity penalties reaching further out, aimed at the sporadic contacts
# (team-mates first, then obstacles) that end v5's held-out episodes; tried and not adopted (no
# fewer contacts at 100 epochs, the other layouts and the all-AUV ratio worse). Direct actions,
# no scripted tracker anywhere. Each line is a difference from recipe=scratch_v5:
defaults:
  - scratch_v5
  - _self_
env:
  reward:
    mate_margin_m: 2.0        # -collision_scale at hull contact, falling to 0 at 2 m (was 1 m)
    obstacle_margin_m: 2.0    # the same for the nearest obstacle's surface (was eq 21's step only)
