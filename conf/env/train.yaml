# Training mode (the paper's procedure): random start point and target, random-waypoint target
# respawned at random whenever an AUV reaches it, a light current and random forcing.
defaults:
  - env_schema
  - paper
  - _self_
random_start: true
capture_reset: true
start_spacing_m: 3.5
target_start_range_m: [5.0, 15.0]
respawn_min_dist_m: 8.0
auv:
  current_mps: [0.1, -0.05]
  force_noise_std: [5.0, 5.0, 2.0]
target:
  motion: random_waypoints
