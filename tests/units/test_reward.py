"""Reward (eqs 21-25): each term on constructed geometries, in isolation and through the env."""

from __future__ import annotations

import pytest
import torch

from tests.helpers import make
from uwmarl.envs import reward
from uwmarl.envs.config import RewardConfig, TargetConfig

T = torch.tensor


def test_collision_reward_eq21_ceil_offsets_and_cap():
    r = reward.collision_reward(T([10.0, 1.5, 1.4, 0.75, 0.5, 0.0]), 1.5)
    # far away: ceil(1.5 / 10) = 1 -> the constant -500 offset; inside: -1000, ...
    assert r.tolist() == [-500.0, -500.0, -1000.0, -1000.0, -1500.0, -5000.0]
    capped = reward.collision_reward(T([1e-9]), 1.5, max_ratio=4.0)
    assert capped.item() == -2000.0


def test_tracking_reward_eq22():
    r = reward.tracking_reward(T([50.0, 2.5, 2.0, 1.0, 0.0]), 2.5)
    assert r.tolist() == [1000.0, 1000.0, 2000.0, 3000.0, 10000.0]


def test_indicator_variant_has_no_offsets():
    ra = reward.collision_reward(T([10.0, 1.5, 1.0]), 1.5, variant="indicator")
    rt = reward.tracking_reward(T([10.0, 2.5, 1.0]), 2.5, variant="indicator")
    assert ra.tolist() == [0.0, 0.0, -500.0]
    assert rt.tolist() == [0.0, 1000.0, 1000.0]


def test_offset_free_variant_is_eq21_22_less_their_far_field_value():
    d = T([10.0, 2.5, 2.4, 1.5, 1.4, 1.0, 0.75, 0.5, 0.0])
    for fn, limit in ((reward.collision_reward, 1.5), (reward.tracking_reward, 2.5)):
        paper, free = fn(d, limit), fn(d, limit, variant="offset_free")
        far = fn(T([1e6]), limit)  # the constant the paper's term pays far from everything
        assert free.tolist() == (paper - far).tolist()
    ra = reward.collision_reward(d, 1.5, variant="offset_free")
    rt = reward.tracking_reward(d, 2.5, variant="offset_free", max_ratio=4.0)
    assert ra.tolist() == [0.0, 0.0, 0.0, 0.0, -500.0, -500.0, -500.0, -1000.0, -4500.0]
    assert rt.tolist() == [0.0, 0.0, 1000.0, 1000.0, 1000.0, 2000.0, 3000.0, 3000.0, 3000.0]
    # just inside the limits it equals the indicator variant; outside both are 0
    for fn, x, limit in ((reward.collision_reward, T([1.49, 3.0]), 1.5),
                         (reward.tracking_reward, T([2.49, 3.0]), 2.5)):  # fmt: skip
        assert fn(x, limit, variant="offset_free").tolist() == fn(
            x, limit, variant="indicator").tolist()


def test_exploration_reward_eq23():
    r = reward.exploration_reward(T([5.0, 5.0, 5.0]), T([4.0, 6.0, 5.0]))
    assert r.tolist() == [2.0, -2.0, 0.0]


def test_total_reward_eq25_weights_and_team_mode():
    ra, rt, re = T([[-500.0, -1000.0]]), T([[1000.0, 2000.0]]), T([[2.0, -2.0]])
    lam = T([60.0])
    w = dict(eps_a=1.0, eps_t=1.0, eps_e=1.0, eps_c=0.01)
    own = reward.total_reward(ra, rt, re, lam, **w)
    assert own[0].tolist() == pytest.approx([502.6, 998.6])
    team = reward.total_reward(ra, rt, re, lam, team=True, **w)
    assert team[0].tolist() == pytest.approx([750.6, 750.6])


def test_env_reward_on_a_constructed_geometry():
    # static target at the origin; AUV 0 2.0 m from it (inside l_max), AUV 1 at 10 m; the first step
    # leaves positions unchanged (eq 4 moves with nu_t = 0), so r_E = 0.
    env = make(
        num_envs=1,
        obstacles_m=[[0.0, -12.0]],
        auv_starts_m=[[-2.0, 0.0], [10.0, 0.0]],
        target_start_m=[0.0, 0.0],
        target=TargetConfig(motion="static"),
    )
    td = env.reset()
    td.set(("agents", "action"), torch.zeros(1, 2, 2))
    out = env.step(td)["next"]
    lam = out["info", "lambda2"].item()
    snr = 71.5 - (20 * torch.log10(T(12.0)) + 12 * 4.13384e-3).item() - 40.411 + 10.0
    assert lam == pytest.approx(2 * snr, abs=0.01)
    want = [-500 + 2000 + 0 + 0.01 * lam, -500 + 1000 + 0 + 0.01 * lam]
    assert out["agents", "reward"][0, :, 0].tolist() == pytest.approx(want, abs=1e-3)


def test_env_collision_term_counts_team_mates_and_scale():
    # AUVs 1.0 m apart (inside the 1.5 m safe distance but not touching: 2 x 0.5 m hull radius)
    env = make(
        num_envs=1,
        obstacles_m=[],
        auv_starts_m=[[0.0, 0.0], [1.2, 0.0]],
        target_start_m=[20.0, 20.0],
        target=TargetConfig(motion="static"),
        reward=RewardConfig(scale=1e-3, eps_c=0.0),
    )
    td = env.reset()
    td.set(("agents", "action"), torch.zeros(1, 2, 2))
    out = env.step(td)["next"]
    # ceil(1.5 / 1.2) = 2 -> -1000; far from the target -> +1000; scaled by 1e-3
    assert out["agents", "reward"][0, :, 0].tolist() == pytest.approx([0.0, 0.0], abs=1e-6)
    assert not out["done"].any()


def test_proximity_penalty_is_graded_and_off_beyond_the_margin():
    gap = torch.tensor([-0.1, 0.0, 0.5, 1.0, 2.0, 5.0])
    r = reward.proximity_penalty(gap, 2.0, scale=100.0)
    assert torch.allclose(r, torch.tensor([-100.0, -100.0, -75.0, -50.0, 0.0, 0.0]))


def test_mate_margin_changes_only_the_close_agents_reward():
    from uwmarl.envs import AUVTrackingEnv
    from uwmarl.envs.config import EnvConfig, RewardConfig

    # Table I starts are 3.5 m apart (2.5 m hull gap): inside a 4 m margin, outside a 2 m one
    rewards = []
    for margin in (0.0, 2.0, 4.0):
        env = AUVTrackingEnv(EnvConfig(reward=RewardConfig(mate_margin_m=margin)), num_envs=1)
        td = env.reset().set(("agents", "action"), torch.zeros(1, 2, 2))
        rewards.append(env.step(td)["next", "agents", "reward"][0, :, 0])
    assert torch.equal(rewards[0], rewards[1])
    gap = 3.5 - 1.0
    want = rewards[0] - 500.0 * (1 - gap / 4.0)
    assert torch.allclose(rewards[2], want, atol=0.5)  # the AUVs barely move in one step


# AUV 0 starts with a 0.5 m hull gap to the thing a margin guards, AUV 1 in open water: 1 m from
# the east wall; 3 m from the centre of the obstacle at (-20, 10) (radius 2 m, hull 0.5 m)
@pytest.mark.parametrize("key, start", [("wall_margin_m", [24.0, 0.0]),
                                        ("obstacle_margin_m", [-20.0, 13.0])])
def test_wall_and_obstacle_margins_charge_only_the_agent_near_them(key, start):
    from uwmarl.envs import AUVTrackingEnv
    from uwmarl.envs.config import EnvConfig, RewardConfig

    rewards = []
    for margin in (0.0, 0.4, 2.0):
        cfg = EnvConfig(auv_starts_m=[start, [0.0, -15.0]],
                        reward=RewardConfig(**{key: margin}))  # fmt: skip
        env = AUVTrackingEnv(cfg, num_envs=1)
        td = env.reset().set(("agents", "action"), torch.zeros(1, 2, 2))
        rewards.append(env.step(td)["next", "agents", "reward"][0, :, 0])
    assert torch.equal(rewards[0], rewards[1])  # 0.5 m gap: outside a 0.4 m margin
    want = rewards[0] - torch.tensor([500.0 * (1 - 0.5 / 2.0), 0.0])
    assert torch.allclose(rewards[2], want, atol=0.5)  # the AUVs barely move in one step


@pytest.mark.parametrize("terminate_on_exit", [True, False])
def test_termination_penalty_charges_only_the_agent_that_ends_the_episode(terminate_on_exit):
    from torchrl.envs.utils import step_mdp

    from uwmarl.envs import AUVTrackingEnv
    from uwmarl.envs.config import EnvConfig, RewardConfig

    # AUV 0 starts 0.1 m inside the east wall and drives east: it leaves the site on step 2
    rewards, ended = [], []
    for penalty in (0.0, 1.0e4):
        cfg = EnvConfig(auv_starts_m=[[24.9, 0.0], [0.0, -20.0]],
                        terminate_on_exit=terminate_on_exit,
                        reward=RewardConfig(termination_penalty=penalty))  # fmt: skip
        env = AUVTrackingEnv(cfg, num_envs=1)
        td, per_step = env.reset(), []
        for _ in range(2):
            out = env.step(td.set(("agents", "action"), torch.tensor([[[1.0, 0.0], [0.0, 0.0]]])))
            per_step.append(out["next", "agents", "reward"][0, :, 0])
            td = step_mdp(out)
        rewards.append(torch.stack(per_step))
        ended.append(bool(out["next", "terminated"].item()))
    assert ended == [terminate_on_exit] * 2
    diff = rewards[1] - rewards[0]
    want = torch.zeros(2, 2)
    if terminate_on_exit:
        want[1, 0] = -1.0e4  # the exiting AUV, on the terminating step only
    assert torch.equal(diff, want)
