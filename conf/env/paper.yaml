# The tracking scenario of Table I: 50 m x 50 m site, 2 AUVs from fixed starts, 4 obstacles, the
# target on a scripted loop from (-14.5, 20.5). Vehicle: REMUS 100 (Prestero 2001), see
# uwmarl/envs/config.py for the sources and the choices the paper leaves open.
defaults:
  - env_schema
  - _self_
n_agents: 2
num_envs: 1
max_steps: 500
site_m: [-25.0, 25.0, -25.0, 25.0]
obstacles_m: [[-20.0, 10.0], [-10.0, -15.0], [0.0, 10.0], [15.0, -15.0]]
obstacle_radius_m: 2.0
safe_distance_m: 1.5
target_distance_m: 2.5
auv_starts_m: [[-18.0, 20.5], [-18.0, 17.0], [-21.5, 20.5], [-21.5, 17.0],
               [-14.5, 17.0], [-18.0, 13.5], [-14.5, 13.5], [-11.0, 17.0]]
auv_start_heading_rad: 0.0
target_start_m: [-14.5, 20.5]
random_start: false
capture_reset: false
terminate_on_collision: true
terminate_on_exit: true
auv:
  mass_kg: 30.48
  izz_kg_m2: 3.45
  added_mass: [0.93, 35.5, 4.88]          # -X_udot kg, -Y_vdot kg, -N_rdot kg m^2
  linear_damping: [0.0, 42.9, 3.0]        # -Y_uv u0, -N_ur u0 at u0 = 1.5 m/s
  quadratic_damping: [1.62, 1310.0, 94.0] # -X_u|u|, -Y_v|v|, -N_r|r|
  max_surge_force_n: 150.0
  max_yaw_moment_nm: 250.0
  max_speed_mps: 3.0
  max_accel_mps2: 5.0
  max_yaw_rate_rps: 1.6
  radius_m: 0.5
  dt_s: 0.2
  n_substeps: 1
  integrator: semi_implicit
  current_mps: [0.0, 0.0]
  force_noise_std: [0.0, 0.0, 0.0]
sonar:
  freq_khz: 20.0
  shipping: 0.5
  wind_mps: 5.0
  source_level_db: 71.5        # obstacles detected within ~10 m, links up to ~35 m
  target_strength_db: 9.0
  directivity_index_db: 10.0
  detection_threshold_db: 10.0
reward:
  variant: paper
  eps_a: 1.0
  eps_t: 1.0
  eps_e: 1.0
  eps_c: 0.01
  max_ratio: 10.0
  team: false
  scale: 1.0
target:
  motion: scripted
  speed_mps: 1.0
  waypoints_m: [[-14.5, 20.5], [10.0, 21.0], [20.0, 5.0], [8.0, -3.0], [-5.0, -5.0], [-15.0, 0.0]]
source:
  kind: truth
