"""Typed schema of the ``env`` config group (``conf/env/*.yaml`` state deltas from it).

The defaults reproduce the tracking scenario of Table I (50 m x 50 m site, two AUVs, four
obstacles; ``env=paper`` adds nothing to them). Everything the paper leaves open is chosen here
and documented at the field:

* **Vehicle.** The paper's 3-DOF model (eqs 1-5) needs a mass matrix and damping. We use the
  REMUS 100 coefficients identified by Prestero (2001), *Verification of a six-degree of freedom
  simulation model for the REMUS autonomous underwater vehicle*, MIT/WHOI MSc thesis, restricted to
  surge / sway / yaw with the body-fixed origin at the centre of gravity:
  m = 30.48 kg, I_zz = 3.45 kg m^2; added mass X_udot = -0.93 kg, Y_vdot = -35.5 kg,
  N_rdot = -4.88 kg m^2; quadratic (cross-flow) drag X_u|u| = -1.62 kg/m, Y_v|v| = -1310 kg/m,
  N_r|r| = -94.0 kg m^2; the speed-proportional lift terms Y_uv = -28.6 kg/m and
  N_ur = -2.00 kg m are linearised at the 1.5 m/s cruise speed into linear damping
  (42.9 kg/s, 3.0 kg m^2/s). Off-diagonal added mass (Y_rdot, N_vdot = 1.93) is dropped so that
  M is diagonal (Fossen 2011, *Handbook of Marine Craft Hydrodynamics and Motion Control*, 6.5).
  G(eta) = 0 in the horizontal plane: for a neutrally buoyant vehicle weight and buoyancy cancel
  and their moments act in roll and pitch only, which this model does not have.
* **Actuators.** Surge force and yaw moment (no sway actuator: the vehicle is underactuated). The
  yaw moment is larger than REMUS's rudder can give so that the paper's |omega| <= 1.6 rad/s is
  reachable (think of a differential-thruster vehicle of the same hull).
* **Sonar.** SL, TS, DI, DT and f are chosen so that obstacles are detected within ~10 m and
  AUV-AUV links fall below DT at ~35 m in the 50 m site (see :class:`SonarConfig`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from uwmarl.config import PhysicsConfig, register


@dataclass
class AUVConfig:
    """3-DOF underactuated AUV (eqs 1-5, 20): REMUS 100 coefficients (Prestero 2001)."""

    mass_kg: float = 30.48
    """Rigid-body mass m in kg (REMUS 100)."""
    izz_kg_m2: float = 3.45
    """Yaw moment of inertia I_zz in kg m^2."""
    added_mass: list[float] = field(default_factory=lambda: [0.93, 35.5, 4.88])
    """-X_udot (kg), -Y_vdot (kg), -N_rdot (kg m^2): added mass in surge, sway, yaw."""
    linear_damping: list[float] = field(default_factory=lambda: [0.0, 42.9, 3.0])
    """Linear damping in surge (kg/s), sway (kg/s), yaw (kg m^2/s); lift terms at 1.5 m/s."""
    quadratic_damping: list[float] = field(default_factory=lambda: [1.62, 1310.0, 94.0])
    """-X_u|u| (kg/m), -Y_v|v| (kg/m), -N_r|r| (kg m^2): quadratic drag."""
    max_surge_force_n: float = 150.0
    """Surge force at action +1, in N (~ m11 * a_max: full throttle gives a_max from rest)."""
    max_yaw_moment_nm: float = 250.0
    """Yaw moment at action +1, in N m (enough to reach max_yaw_rate_rps against N_r|r|)."""
    max_speed_mps: float = 3.0
    """Speed limit |(u, v)| in m/s (Table I, eq 20)."""
    max_accel_mps2: float = 5.0
    """Limit on |d(u, v)/dt| in m/s^2 (Table I)."""
    max_yaw_rate_rps: float = 1.6
    """Limit on |r| in rad/s (Table I, eq 20)."""
    radius_m: float = 0.5
    """Hull radius in m used for contact (collision) tests; REMUS 100 is 1.6 m x 0.19 m."""
    dt_s: float = 0.2
    """Control period Delta T of eqs 4-5, in s."""
    n_substeps: int = 1
    """Integration sub-steps per control period (the action is held)."""
    integrator: str = "semi_implicit"
    """``euler`` (eq 5 as written) or ``semi_implicit`` (damping implicit: stable at any dt)."""
    current_mps: list[float] = field(default_factory=lambda: [0.0, 0.0])
    """Constant, irrotational ocean current (east, north) in m/s, earth-fixed."""
    force_noise_std: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Std of the random disturbance sigma per step: surge N, sway N, yaw N m (0 = off)."""


@dataclass
class SonarConfig:
    """Active sonar (eqs 6-10) and acoustic links (eq 12). All levels in dB.

    With the defaults NL(20 kHz) = 40.4 dB re 1 uPa^2/Hz (wind dominates), so the link SNR of eq 12
    reaches DT at TL = SL - NL + DI - DT = 31.1 dB, i.e. ~35 m, and the echo margin of eq 6 reaches
    0 at 2 TL = 40.1 dB, i.e. ~10 m. SL is a low-power setting chosen so that both ranges are
    meaningful in a 50 m site (a louder source with a receiver bandwidth in NL scales the same).
    """

    freq_khz: float = 20.0
    """Centre frequency f in kHz (eqs 7-10)."""
    shipping: float = 0.5
    """Shipping activity factor s in [0, 1] (eq 10)."""
    wind_mps: float = 5.0
    """Wind speed w in m/s (eq 10)."""
    source_level_db: float = 71.5
    """Source level SL in dB re 1 uPa at 1 m."""
    target_strength_db: float = 9.0
    """Target strength TS of an obstacle in dB (eq 6)."""
    directivity_index_db: float = 10.0
    """Directivity index DI in dB."""
    detection_threshold_db: float = 10.0
    """Detection threshold DT in dB: echo margin >= 0 detects (eq 6), SNR >= DT links (eq 13)."""


@dataclass
class RewardConfig:
    """Reward of eqs 21-25 (Table I weights)."""

    variant: str = "paper"
    """``paper`` (ceil terms of eqs 21-22), ``indicator`` (a flat penalty / bonus only inside
    range) or ``offset_free`` (the ceil terms less their far-field value: 0 outside, graded
    inside); ``uwmarl.envs.reward.VARIANTS``."""
    eps_a: float = 1.0
    """Weight eps_A of collision avoidance r_A (eq 25)."""
    eps_t: float = 1.0
    """Weight eps_T of keep-tracking r_T."""
    eps_e: float = 1.0
    """Weight eps_E of exploration r_E."""
    eps_c: float = 0.01
    """Weight eps_C of connectivity r_C = lambda_2."""
    collision_scale: float = 500.0
    """Magnitude of r_A per unit of ceil(l_safe / l) (eq 21)."""
    tracking_scale: float = 1000.0
    """Magnitude of r_T per unit of ceil(l_max / l) (eq 22)."""
    exploration_scale: float = 2.0
    """Magnitude of r_E (eq 23)."""
    exploration_mode: str = "sign"
    """``sign`` (eq 23 as written: +-scale for any approach / retreat) or ``progress`` (+-scale
    times the distance gained over the distance covered in one step at full speed)."""
    max_ratio: float = 10.0
    """Cap on the ceil terms of eqs 21-22 (they blow up as l -> 0)."""
    mate_margin_m: float = 0.0
    """Beyond the paper (0 = off): add to r_A a graded team-mate penalty, ``-collision_scale``
    at hull contact falling linearly to 0 at this hull-to-hull gap in m."""
    wall_margin_m: float = 0.0
    """Beyond the paper (0 = off): add to r_A a graded wall penalty, ``-collision_scale`` with
    the hull at a site wall falling linearly to 0 at this gap in m (eq 21 counts obstacles and
    team-mates only, so nothing but the episode's end warns an AUV off the boundary)."""
    obstacle_margin_m: float = 0.0
    """Beyond the paper (0 = off): add to r_A a graded obstacle penalty, ``-collision_scale``
    with the hull at the nearest obstacle's surface falling linearly to 0 at this gap in m (eq 21
    alone is flat inside ``safe_distance_m`` and 0 beyond it)."""
    termination_penalty: float = 0.0
    """Beyond the paper (0 = off): subtracted from r_A of each AUV whose contact or site exit
    ends the episode (only where that event terminates: ``terminate_on_collision`` /
    ``terminate_on_exit``). Eq 21 alone charges a contact a few steps of ``collision_scale``;
    without the ``paper`` variant's constant per-step offsets, staying in the episode is worth
    little until the AUVs track, so ending it is nearly free. Raw units, like the other scales."""
    team: bool = False
    """If true every agent gets the team mean of the per-agent terms (plus the shared r_C)."""
    scale: float = 1.0
    """Overall factor applied to R (e.g. 1e-3 brings the paper's rewards to O(1))."""


@dataclass
class TargetConfig:
    """Target motion. Its speed stays below the AUVs' (max_speed_mps)."""

    motion: str = "scripted"
    """``static``, ``scripted`` (loop through waypoints_m), ``random_waypoints`` or ``evasive``."""
    speed_mps: float = 1.0
    """Target speed in m/s."""
    waypoints_m: list[list[float]] = field(
        default_factory=lambda: [
            [-14.5, 20.5],
            [10.0, 21.0],
            [20.0, 5.0],
            [8.0, -3.0],
            [-5.0, -5.0],
            [-15.0, 0.0],
        ]
    )
    """Scripted loop (x, y) in m, visited in order from the start position."""
    avoid_distance_m: float = 3.0
    """Obstacle surfaces and walls closer than this repel the target (m)."""
    flee_radius_m: float = 8.0
    """``evasive``: the target flees the nearest AUV when it is closer than this (m)."""
    flee_fraction: float = 1.0
    """``evasive``: the share of the batch's targets that flee (its first ``round(f * B)`` rows,
    for the whole run); the others wander like ``random_waypoints``. Below 1 a training batch
    mixes evasive and wandering targets (beyond the paper; 1 = every target flees)."""
    clearance_m: float = 2.0
    """Random waypoints / respawn points keep this clearance from obstacles and walls (m)."""


@dataclass
class LocalizerFeedConfig:
    """The localization stage as a target-position source: seafloor sensors, eq 16, estimator."""

    physics: PhysicsConfig = field(default_factory=lambda: PhysicsConfig(depth_m=[0.0, 20.0]))
    """Layered sea of the tracking site (default: 20 m of water, as ``physics=shallow20m``)."""
    n_lines: int = 1
    """Sensor lines parallel to x across the site (default: one line of 40, the layout of
    ``data=tracking50m`` that the tracking-site localizer is trained on)."""
    sensors_per_line: int = 40
    """Sensors per line, evenly spaced in x."""
    noise_eta: float = 0.1
    """Relative noise eta of eq 16."""
    noise_floor_v_per_m: float = 0.0
    """Additive noise floor in V/m (0 = off)."""
    refresh_every: int = 1
    """A new fix every k env steps (and at reset) (default: every step, 0.2 s)."""
    predict: str = "hold"
    """What is broadcast between fixes (``uwmarl.envs.target_feed.PREDICTORS``): ``hold`` (the
    last fix, Algorithm 1 as written) or ``constant_velocity`` (beyond the paper: the last fix
    extrapolated with the velocity of the last two fixes)."""
    predict_max_speed_mps: float = 2.0
    """``constant_velocity``: cap on the extrapolation speed in m/s (above every target speed of
    the project; a gross fix or a respawn must not fling the estimate across the site)."""
    estimator: str = "grid_match"
    """Registered estimator name (``grid_match``: nearest field on a grid; trained nets later)."""
    checkpoint: str | None = None
    """Checkpoint of a trained estimator, if the estimator needs one."""
    grid_step_m: float = 1.0
    """``grid_match``: spacing of the candidate grid in m."""


@dataclass
class SourceConfig:
    """Where the AUVs' target position comes from (broadcast by the base station)."""

    kind: str = "truth"
    """``truth``, ``noisy`` (Gaussian) or ``localizer`` (the localization stage)."""
    noise_std_m: float = 1.0
    """``noisy``: std of the Gaussian error per axis in m."""
    localizer: LocalizerFeedConfig = field(default_factory=LocalizerFeedConfig)
    """``localizer``: sensors, noise and estimator."""


@dataclass
class EnvConfig:
    """The multi-AUV tracking environment (Sec II-A..C, III; Table I)."""

    n_agents: int = 2
    """Number of AUVs N (1..8; 1 = single-AUV setting)."""
    num_envs: int = 1
    """Batch size B of parallel environments."""
    max_steps: int = 500
    """Time limit in steps (a truncation, not a termination)."""
    site_m: list[float] = field(default_factory=lambda: [-25.0, 25.0, -25.0, 25.0])
    """Site [x_min, x_max, y_min, y_max] in m (Table I: 50 m x 50 m)."""
    obstacles_m: list[list[float]] = field(
        default_factory=lambda: [[-20.0, 10.0], [-10.0, -15.0], [0.0, 10.0], [15.0, -15.0]]
    )
    """Obstacle centres (x, y) in m (Table I)."""
    obstacle_radius_m: float = 2.0
    """Obstacle radius in m (not given in the paper)."""
    obstacle_layout: str = "fixed"
    """``fixed``: the obstacles are ``obstacles_m``. ``random`` (beyond the paper, a training
    option): every seed of the env (``set_seed``: once per training epoch) draws a fresh layout of
    ``len(obstacles_m)`` obstacles from its own stream of that seed, uniform inside the site with
    ``layout_min_gap_m`` between surfaces and to the walls, so a policy cannot memorise one
    layout."""
    layout_min_gap_m: float = 3.0
    """``obstacle_layout=random``: surface-to-surface gap between obstacles and to the walls, at
    least (m; Table I's layout has 3 m to the nearest wall)."""
    safe_distance_m: float = 1.5
    """Safe distance l_min in m (Table I, eq 21)."""
    target_distance_m: float = 2.5
    """Target distance l_max in m (Table I, eq 22); also the capture distance."""
    auv_starts_m: list[list[float]] = field(
        default_factory=lambda: [
            [-18.0, 20.5],
            [-18.0, 17.0],
            [-21.5, 20.5],
            [-21.5, 17.0],
            [-14.5, 17.0],
            [-18.0, 13.5],
            [-14.5, 13.5],
            [-11.0, 17.0],
        ]
    )
    """Fixed starts (x, y) in m; the first N are used (Table I gives the first two)."""
    auv_start_heading_rad: float = 0.0
    """Fixed start heading in rad (0 = east)."""
    target_start_m: list[float] = field(default_factory=lambda: [-14.5, 20.5])
    """Fixed target start (x, y) in m (Table I)."""
    random_start: bool = False
    """Training mode: random start point O, AUVs on a ring around it, random target."""
    start_spacing_m: float = 3.5
    """Random starts: spacing between neighbouring AUVs on the ring in m."""
    target_start_range_m: list[float] = field(default_factory=lambda: [5.0, 15.0])
    """Random starts: target distance from O in m, [min, max]."""
    capture_reset: bool = False
    """Training mode: a target reached by an AUV is respawned at random (the paper's procedure)."""
    capture_hold_steps: int = 1
    """``capture_reset``: the target respawns once some AUV has kept it within the target distance
    for this many consecutive steps (1: on first approach, the paper's procedure; larger values let
    training also see the team following the target at close range, as evaluation does)."""
    respawn_min_dist_m: float = 8.0
    """Respawned targets keep at least this distance from every AUV (m)."""
    terminate_on_collision: bool = True
    """Contact with an obstacle or a team-mate ends the episode."""
    terminate_on_exit: bool = True
    """Leaving the site ends the episode (else the AUV is held at the boundary)."""
    obs_near_m: float = 0.0
    """Near-field observation block (0 = off): for the target, each team-mate and each detected
    obstacle, ``clip(1 - gap / obs_near_m, 0, 1)``, where the gap is the distance to the target
    estimate, between hulls, or from the hull to the obstacle surface (m). The base layout
    normalises positions by the site half-width (1 m = 0.04), too coarse for a network to resolve
    the last metre before a contact; this block resolves it."""
    obs_mate_velocity: bool = False
    """Team-mate motion block (beyond the paper's observation, off by default): for each
    team-mate, its velocity relative to the AUV, in the AUV's body frame, over ``max_speed_mps``
    (2 per mate, appended last; positions and velocities come over the same acoustic link). The
    base layout gives team-mates' positions only, so from one observation an AUV cannot tell a
    team-mate closing at 6 m/s (1.2 m per step) from one at rest."""
    obs_obstacles_sorted: bool = False
    """Beyond the paper's observation (off by default): the obstacle entries (and the obstacles'
    part of the near-field block) come nearest first, detected obstacles by surface distance
    before the undetected ones (whose entries are zeros). Unsorted, entry k is always obstacle k,
    so with one training layout a network can tie each entry to one place in the site, and with
    fresh layouts it must learn the same avoidance once per entry; sorted, the first entry is
    always the most pressing obstacle, whatever the layout, and the observation is invariant to
    the order in which ``obstacles_m`` lists them."""
    compile: bool = False
    """``torch.compile`` the step's kernels (dynamics, geometry, observation, reward, target
    steering; :mod:`uwmarl.envs.kernels`): faster at large B, results equal to eager ones to float
    rounding (not bit for bit); the first step compiles (~10-30 s, a C++ compiler on CPU)."""
    nonfinite_action: str = "error"
    """A NaN or infinite action: ``error`` (one-line error naming the agent and the env index) or
    ``zero`` (that entry acts as 0; ``AUVTrackingEnv.nonfinite_actions`` counts them and a warning
    says so once). No non-finite value ever enters the simulator."""
    action_mode: str = "direct"
    """``direct``: the action is (surge force, yaw moment) / max. ``residual``: the action is a
    correction to the scripted tracker's (``uwmarl.envs.HeuristicTracker`` on the same
    observation): applied = clip(heuristic + ``residual_scale`` * action, -1, 1), so a zero action
    reproduces the tracker (residual policy learning)."""
    residual_scale: float = 0.5
    """``action_mode=residual``: weight of the learned correction."""
    auv: AUVConfig = field(default_factory=AUVConfig)
    """Vehicle dynamics and limits."""
    sonar: SonarConfig = field(default_factory=SonarConfig)
    """Sonar and acoustic links."""
    reward: RewardConfig = field(default_factory=RewardConfig)
    """Reward terms and weights."""
    target: TargetConfig = field(default_factory=TargetConfig)
    """Target motion."""
    source: SourceConfig = field(default_factory=SourceConfig)
    """Target position source."""


register("env", EnvConfig)
