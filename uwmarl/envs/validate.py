"""Validation of the ``env`` config: a bad value raises a one-line ``ConfigError`` naming its key.

This is the thin public layer; the pure functions below it assume valid input.
"""

from __future__ import annotations

import math

from uwmarl.envs.config import EnvConfig
from uwmarl.envs.reward import EXPLORATION_MODES, VARIANTS
from uwmarl.envs.scenario import layout_margin_m
from uwmarl.envs.target_feed import PREDICTORS, SOURCES, estimator_names
from uwmarl.envs.target_motion import TARGET_MOTIONS
from uwmarl.utils import ConfigError

MAX_AGENTS = 8
ACTION_MODES = ("direct", "residual")
NONFINITE_ACTIONS = ("error", "zero")
OBSTACLE_LAYOUTS = ("fixed", "random")
INTEGRATORS = ("euler", "semi_implicit")


def _fail(key: str, msg: str) -> None:
    raise ConfigError(f"env.{key} {msg}")


def _finite(key: str, v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        _fail(key, f"must be a number, got {v!r}")
    if not math.isfinite(f):
        _fail(key, f"must be finite, got {v!r}")
    return f


def _positive(key: str, v) -> None:
    if _finite(key, v) <= 0:
        _fail(key, f"must be > 0, got {v}")


def _nonneg(key: str, v) -> None:
    if _finite(key, v) < 0:
        _fail(key, f"must be >= 0, got {v}")


def _vec(key: str, v, n: int) -> list[float]:
    if v is None or len(v) != n:
        _fail(key, f"must have {n} values, got {v!r}")
    return [_finite(f"{key}[{i}]", x) for i, x in enumerate(v)]


def _one_of(key: str, v, allowed) -> None:
    if v not in allowed:
        _fail(key, f"must be one of {sorted(allowed)}, got {v!r}")


def validate_env_config(
    cfg: EnvConfig, *, num_envs: int | None = None, estimator_given: bool = False
) -> None:
    """Check ``cfg`` (and the batch size); raise ConfigError on the first bad value."""
    n = cfg.n_agents
    if not isinstance(n, int) or not 1 <= n <= MAX_AGENTS:
        _fail("n_agents", f"must be in 1..{MAX_AGENTS}, got {n}")
    b = cfg.num_envs if num_envs is None else num_envs
    if not isinstance(b, int) or b < 1:
        _fail("num_envs", f"must be >= 1, got {b}")
    if not isinstance(cfg.max_steps, int) or cfg.max_steps < 1:
        _fail("max_steps", f"must be >= 1, got {cfg.max_steps}")

    x0, x1, y0, y1 = _vec("site_m", cfg.site_m, 4)
    if not (x0 < x1 and y0 < y1):
        _fail("site_m", f"must be [x_min, x_max, y_min, y_max] with min < max, got {cfg.site_m}")

    def inside(xy, margin=0.0) -> bool:
        return x0 + margin <= xy[0] <= x1 - margin and y0 + margin <= xy[1] <= y1 - margin

    _nonneg("obstacle_radius_m", cfg.obstacle_radius_m)
    for i, c in enumerate(cfg.obstacles_m):
        xy = _vec(f"obstacles_m[{i}]", c, 2)
        if not inside(xy):
            _fail(f"obstacles_m[{i}]", f"= {list(c)} lies outside the site {cfg.site_m}")
    _one_of("obstacle_layout", cfg.obstacle_layout, OBSTACLE_LAYOUTS)
    _positive("layout_min_gap_m", cfg.layout_min_gap_m)
    if cfg.obstacle_layout == "random" and not cfg.random_start:
        _fail("obstacle_layout", "= 'random' needs random_start=true (fixed starts could lie "
                                 "inside a drawn obstacle)")
    if (cfg.obstacle_layout == "random" and cfg.obstacles_m
            and layout_margin_m(cfg.obstacle_radius_m, cfg.site_m, cfg.layout_min_gap_m) is None):
        _fail("layout_min_gap_m", f"= {cfg.layout_min_gap_m} leaves no room for an obstacle of "
                                  f"radius {cfg.obstacle_radius_m} in the site {cfg.site_m}")
    for key in ("safe_distance_m", "target_distance_m"):
        _positive(key, getattr(cfg, key))
    _nonneg("respawn_min_dist_m", cfg.respawn_min_dist_m)
    _nonneg("obs_near_m", cfg.obs_near_m)
    if not isinstance(cfg.capture_hold_steps, int) or cfg.capture_hold_steps < 1:
        _fail("capture_hold_steps", f"must be an integer >= 1, got {cfg.capture_hold_steps}")
    if cfg.action_mode not in ACTION_MODES:
        _fail("action_mode", f"= {cfg.action_mode!r}; choose from {list(ACTION_MODES)}")
    _positive("residual_scale", cfg.residual_scale)
    _one_of("nonfinite_action", cfg.nonfinite_action, NONFINITE_ACTIONS)
    _positive("start_spacing_m", cfg.start_spacing_m)
    lo, hi = _vec("target_start_range_m", cfg.target_start_range_m, 2)
    if not 0 <= lo <= hi:
        _fail(
            "target_start_range_m", f"must satisfy 0 <= min <= max, got {cfg.target_start_range_m}"
        )
    _finite("auv_start_heading_rad", cfg.auv_start_heading_rad)

    def check_free(key: str, xy) -> None:
        if not inside(xy):
            _fail(key, f"= {list(xy)} lies outside the site {cfg.site_m}")
        for j, c in enumerate(cfg.obstacles_m):
            if math.dist(xy, c) <= cfg.obstacle_radius_m:
                _fail(key, f"= {list(xy)} lies inside obstacle {j} at {list(c)}")

    if not cfg.random_start:
        if len(cfg.auv_starts_m) < n:
            _fail(
                "auv_starts_m",
                f"needs at least n_agents = {n} positions, got {len(cfg.auv_starts_m)}",
            )
        starts = []
        for i in range(n):
            xy = _vec(f"auv_starts_m[{i}]", cfg.auv_starts_m[i], 2)
            check_free(f"auv_starts_m[{i}]", xy)
            for j, other in enumerate(starts):  # in contact at the start: episodes end at once
                if math.dist(xy, other) <= 2 * cfg.auv.radius_m:
                    _fail(f"auv_starts_m[{i}]", f"= {list(xy)} is within two hull radii "
                          f"(2 x auv.radius_m = {2 * cfg.auv.radius_m} m) of auv_starts_m[{j}]")
            starts.append(xy)
        check_free("target_start_m", _vec("target_start_m", cfg.target_start_m, 2))

    a = cfg.auv
    for key in (
        "mass_kg",
        "izz_kg_m2",
        "max_speed_mps",
        "max_accel_mps2",
        "max_yaw_rate_rps",
        "dt_s",
        "max_surge_force_n",
        "max_yaw_moment_nm",
    ):
        _positive(f"auv.{key}", getattr(a, key))
    _nonneg("auv.radius_m", a.radius_m)
    for key in ("added_mass", "linear_damping", "quadratic_damping", "force_noise_std"):
        for i, v in enumerate(_vec(f"auv.{key}", getattr(a, key), 3)):
            _nonneg(f"auv.{key}[{i}]", v)
    _vec("auv.current_mps", a.current_mps, 2)
    if not isinstance(a.n_substeps, int) or a.n_substeps < 1:
        _fail("auv.n_substeps", f"must be >= 1, got {a.n_substeps}")
    _one_of("auv.integrator", a.integrator, INTEGRATORS)

    s = cfg.sonar
    _positive("sonar.freq_khz", s.freq_khz)
    if not 0.0 <= _finite("sonar.shipping", s.shipping) <= 1.0:
        _fail("sonar.shipping", f"must be in [0, 1], got {s.shipping}")
    _nonneg("sonar.wind_mps", s.wind_mps)
    for key in ("source_level_db", "target_strength_db", "directivity_index_db"):
        _finite(f"sonar.{key}", getattr(s, key))
    _nonneg("sonar.detection_threshold_db", s.detection_threshold_db)

    r = cfg.reward
    _one_of("reward.variant", r.variant, VARIANTS)
    _one_of("reward.exploration_mode", r.exploration_mode, EXPLORATION_MODES)
    for key in ("eps_a", "eps_t", "eps_e", "eps_c", "scale"):
        _finite(f"reward.{key}", getattr(r, key))
    for key in ("collision_scale", "tracking_scale", "exploration_scale", "mate_margin_m",
                "wall_margin_m", "obstacle_margin_m", "termination_penalty"):
        _nonneg(f"reward.{key}", getattr(r, key))
    if _finite("reward.max_ratio", r.max_ratio) < 1:
        _fail("reward.max_ratio", f"must be >= 1, got {r.max_ratio}")

    t = cfg.target
    _one_of("target.motion", t.motion, TARGET_MOTIONS)
    _nonneg("target.speed_mps", t.speed_mps)
    if t.speed_mps >= a.max_speed_mps:
        _fail(
            "target.speed_mps",
            f"must be below auv.max_speed_mps = {a.max_speed_mps}, got {t.speed_mps}",
        )
    for key in ("avoid_distance_m", "flee_radius_m"):
        _positive(f"target.{key}", getattr(t, key))
    _nonneg("target.clearance_m", t.clearance_m)
    if not 0.0 <= _finite("target.flee_fraction", t.flee_fraction) <= 1.0:
        _fail("target.flee_fraction", f"must lie in [0, 1], got {t.flee_fraction}")
    if t.motion == "scripted":
        if not t.waypoints_m:
            _fail("target.waypoints_m", "must list at least one (x, y) for motion=scripted")
        for i, w in enumerate(t.waypoints_m):
            xy = _vec(f"target.waypoints_m[{i}]", w, 2)
            if not inside(xy):
                _fail(f"target.waypoints_m[{i}]", f"= {list(w)} lies outside the site {cfg.site_m}")

    src = cfg.source
    _one_of("source.kind", src.kind, SOURCES)
    _nonneg("source.noise_std_m", src.noise_std_m)
    if src.kind == "localizer":
        loc = src.localizer
        for key in ("n_lines", "sensors_per_line", "refresh_every"):
            v = getattr(loc, key)
            if not isinstance(v, int) or v < 1:
                _fail(f"source.localizer.{key}", f"must be an integer >= 1, got {v}")
        _nonneg("source.localizer.noise_eta", loc.noise_eta)
        _nonneg("source.localizer.noise_floor_v_per_m", loc.noise_floor_v_per_m)
        _positive("source.localizer.grid_step_m", loc.grid_step_m)
        _one_of("source.localizer.predict", loc.predict, PREDICTORS)
        _positive("source.localizer.predict_max_speed_mps", loc.predict_max_speed_mps)
        if not estimator_given:
            _one_of("source.localizer.estimator", loc.estimator, estimator_names())
