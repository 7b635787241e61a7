# @package _global_
# The from-scratch MASAC recipe, fourth version (README "Stage 2b", "Team-mate and wall penalties,
# a 5 s hold and fleeing targets"): recipe=scratch_v3 with graded penalties near team-mates and
# walls, the target held 5 s before it respawns, and half the training targets fleeing the
# nearest AUV (at the training target's 1 m/s; the suite's evasive target flees at 1.5 m/s, so
# that scenario is held out in speed and seeds only). Direct actions, no scripted tracker
# anywhere. Each line is a difference from recipe=scratch_v3:
defaults:
  - scratch_v3
  - _self_
env:
  capture_hold_steps: 25      # 5 s within range before the target respawns (was 10: 2 s)
  reward:
    mate_margin_m: 1.0        # -collision_scale at hull contact, falling to 0 at 1 m from a mate
    wall_margin_m: 1.0        # the same within 1 m of a site wall
  target:
    motion: evasive           # the envs' targets follow random waypoints ...
    flee_fraction: 0.5        # ... and half of them (rows < B/2) flee the nearest AUV instead
