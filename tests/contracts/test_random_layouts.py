"""``env.obstacle_layout=random``: a valid layout per env seed, from its own stream, used by every
part of the env (geometry, observations, global state, target motion, starts)."""

from __future__ import annotations

import numpy as np
import torch

from uwmarl.envs import AUVTrackingEnv, scenario
from uwmarl.envs.config import EnvConfig


def _cfg(**kw) -> EnvConfig:
    return EnvConfig(random_start=True, obstacle_layout="random", **kw)


def test_each_seed_draws_a_valid_layout_reproducibly():
    cfg = _cfg()
    env = AUVTrackingEnv(cfg, num_envs=4, seed=0)
    layouts = []
    for seed in range(20):
        env.set_seed(seed)
        c = env.centres.numpy()
        layouts.append(c.copy())
        assert c.shape == (4, 2)
        margin = cfg.obstacle_radius_m + cfg.layout_min_gap_m
        assert (np.abs(c) <= 25 - margin + 1e-3).all()
        gaps = np.linalg.norm(c[:, None] - c[None], axis=-1) + np.eye(4) * 1e9
        assert gaps.min() >= 2 * cfg.obstacle_radius_m + cfg.layout_min_gap_m - 1e-3
        # a pure function of the seed: a fresh env with the same seed has the same layout
        assert np.array_equal(AUVTrackingEnv(cfg, num_envs=1, seed=seed).centres.numpy(), c)
    assert len({c.tobytes() for c in layouts}) == 20
    # a fixed layout is the configured one
    fixed = AUVTrackingEnv(EnvConfig(random_start=True), num_envs=1, seed=3)
    assert fixed.centres.tolist() == EnvConfig().obstacles_m


def test_the_layout_has_its_own_stream():
    # the env's generator is the same with a fixed or a random layout: starts and waypoints are
    # drawn from the same numbers, only the obstacles differ
    a = AUVTrackingEnv(_cfg(), num_envs=2, seed=7)
    b = AUVTrackingEnv(EnvConfig(random_start=True), num_envs=2, seed=7)
    assert torch.equal(a.rng.get_state(), b.rng.get_state())
    assert not torch.equal(a.centres, b.centres)


def test_every_part_of_the_env_sees_the_drawn_layout():
    env = AUVTrackingEnv(_cfg(n_agents=2), num_envs=64, seed=11)
    td = env.reset()
    c = env.centres
    # the global state carries the drawn centres
    k = c.shape[0]
    state = td["state"][0]
    centres_in_state = state[-3 * k:].reshape(k, 3)[:, :2] * env.half + env.site_centre
    assert torch.allclose(centres_in_state, c, atol=1e-4)
    # random starts keep their clearance from the drawn obstacles
    xy = env._eta[..., :2]
    assert (scenario.obstacle_distance(xy, c, env.radii) > 0).all()
    assert env.arena.centres is env.centres  # the target moves among the same obstacles
    # the sonar detects the drawn obstacles: the detected flags follow the drawn centres
    d = scenario.obstacle_distance(xy, c, env.radii)
    det = td["agents", "observation"][..., env.obs_layout["obstacles"]].reshape(64, 2, k, 4)[..., 0]
    assert torch.equal(det > 0, d <= env.detection_range_m)
