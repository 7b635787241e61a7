# Training mode (the paper's procedure): random start point and target, random-waypoint target
# respawned at random whenever an AUV reaches it, a light current and random forcing.
defaults:
  - env_schema
  - paper
  - _self_
random_start: true                    # random start point O, AUVs on a ring, random target
capture_reset: true                   # respawn the target once an AUV reaches it
auv:
  current_mps: [0.1, -0.05]           # a light current (the suite's disturbed scenario: 0.2, -0.1)
  force_noise_std: [5.0, 5.0, 2.0]    # random forcing, N / N / N m per step
target:
  motion: random_waypoints            # the paper's training target
