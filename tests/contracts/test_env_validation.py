"""Bad input gives a one-line ConfigError naming the key; every env config composes and builds."""

from __future__ import annotations

from dataclasses import replace

import pytest
from omegaconf import OmegaConf

from tests.helpers import CONF, compose
from uwmarl.envs import AUVTrackingEnv, EnvConfig, make_env
from uwmarl.envs.config import AUVConfig, RewardConfig, SourceConfig, TargetConfig
from uwmarl.utils import ConfigError

BAD = [
    (dict(n_agents=0), "env.n_agents must be in 1..8, got 0"),
    (dict(n_agents=9), "env.n_agents"),
    (dict(obstacles_m=[[0.0, 10.0], [40.0, 0.0]]), "env.obstacles_m[1]"),
    (dict(safe_distance_m=-1.0), "env.safe_distance_m must be > 0"),
    (dict(target_distance_m=0.0), "env.target_distance_m"),
    (dict(obstacle_radius_m=-0.5), "env.obstacle_radius_m"),
    (dict(site_m=[10.0, -10.0, -5.0, 5.0]), "env.site_m"),
    (dict(target=TargetConfig(motion="teleport")), "env.target.motion must be one of"),
    (dict(target=TargetConfig(speed_mps=3.5)), "env.target.speed_mps"),
    (dict(target=TargetConfig(flee_fraction=1.5)), "env.target.flee_fraction"),
    (dict(source=SourceConfig(kind="oracle")), "env.source.kind must be one of"),
    (dict(reward=RewardConfig(variant="dense")), "env.reward.variant"),
    (dict(action_mode="delta"), "env.action_mode"),
    (dict(residual_scale=0.0), "env.residual_scale must be > 0"),
    (dict(auv=AUVConfig(integrator="rk4")), "env.auv.integrator"),
    (dict(auv=AUVConfig(dt_s=0.0)), "env.auv.dt_s"),
    (dict(auv=AUVConfig(quadratic_damping=[1.0, -1.0, 1.0])), "env.auv.quadratic_damping[1]"),
    (dict(auv_starts_m=[[-20.0, 10.0], [0.0, 0.0]]), "env.auv_starts_m[0]"),
    (dict(n_agents=3, auv_starts_m=[[0.0, 0.0], [3.0, 0.0]]), "env.auv_starts_m needs"),
    (dict(max_steps=0), "env.max_steps"),
    (dict(reward=RewardConfig(termination_penalty=-1.0)), "env.reward.termination_penalty"),
    (dict(reward=RewardConfig(obstacle_margin_m=-0.5)), "env.reward.obstacle_margin_m"),
    (dict(obstacle_layout="shuffled"), "env.obstacle_layout must be one of"),
    (dict(obstacle_layout="random"), "env.obstacle_layout = 'random' needs random_start=true"),
    (dict(obstacle_layout="random", random_start=True, layout_min_gap_m=30.0),
     "env.layout_min_gap_m = 30.0 leaves no room"),
    (dict(layout_min_gap_m=0.0), "env.layout_min_gap_m must be > 0"),
]


@pytest.mark.parametrize(("overrides", "message"), BAD, ids=[m for _, m in BAD])
def test_bad_config_names_the_key(overrides, message):
    with pytest.raises(ConfigError) as err:
        AUVTrackingEnv(replace(EnvConfig(), **overrides))
    text = str(err.value)
    assert message in text and "\n" not in text


def test_bad_batch_size_and_localizer_keys():
    with pytest.raises(ConfigError, match="env.num_envs"):
        AUVTrackingEnv(EnvConfig(), num_envs=0)
    src = SourceConfig(kind="localizer")
    src.localizer.refresh_every = 0
    with pytest.raises(ConfigError, match="env.source.localizer.refresh_every"):
        AUVTrackingEnv(replace(EnvConfig(), source=src))
    src = SourceConfig(kind="localizer")
    src.localizer.estimator = "nope"
    with pytest.raises(ConfigError, match="env.source.localizer.estimator"):
        AUVTrackingEnv(replace(EnvConfig(), source=src))
    for key, bad in (("predict", "kalman"), ("predict_max_speed_mps", 0.0),
                     ("predict_max_speed_mps", float("nan"))):  # fmt: skip
        src = SourceConfig(kind="localizer")
        setattr(src.localizer, key, bad)
        with pytest.raises(ConfigError, match=f"env.source.localizer.{key}"):
            AUVTrackingEnv(replace(EnvConfig(), source=src))


@pytest.mark.parametrize("name", sorted(p.stem for p in (CONF / "env").glob("*.yaml")))
def test_every_env_config_composes_and_builds(name):
    cfg = compose(f"env={name}", config="config", profile=None)
    env = make_env(cfg, num_envs=2)
    assert isinstance(env.config, EnvConfig) and env.batch_size == (2,)
    assert env.config == OmegaConf.to_object(cfg.env)  # built from the file's values
    env.rollout(3)


def test_paper_yaml_is_table_one():
    cfg = compose("env=paper", config="config", profile=None)
    e = OmegaConf.to_object(cfg.env)
    assert e.n_agents == 2 and e.site_m == [-25.0, 25.0, -25.0, 25.0]
    assert e.auv_starts_m[:2] == [[-18.0, 20.5], [-18.0, 17.0]] and e.target_start_m == [
        -14.5,
        20.5,
    ]
    assert e.obstacles_m == [[-20.0, 10.0], [-10.0, -15.0], [0.0, 10.0], [15.0, -15.0]]
    assert (e.safe_distance_m, e.target_distance_m) == (1.5, 2.5)
    assert (e.auv.max_speed_mps, e.auv.max_accel_mps2, e.auv.max_yaw_rate_rps) == (3.0, 5.0, 1.6)
    r = e.reward
    assert (r.eps_a, r.eps_t, r.eps_e, r.eps_c) == (1.0, 1.0, 1.0, 0.01)
    assert e == EnvConfig(), "paper.yaml and the dataclass defaults agree"


def test_make_env_rejects_wrong_types_in_one_line():
    with pytest.raises(ConfigError, match="env config is invalid"):
        make_env(OmegaConf.create({"n_agents": "two"}))
