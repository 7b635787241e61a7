"""The scripted tracker keeps an AUV within the target distance most of the time."""

from __future__ import annotations

import pytest
import torch

from tests.helpers import Const, make, train_cfg
from uwmarl.envs import AUVTrackingEnv, HeuristicTracker
from uwmarl.envs.config import TargetConfig


def _within_fraction(td, l_max=2.5):
    d = td["next", "agents", "info", "dist_target"].amin(-2).squeeze(-1)  # (B, T)
    return (d <= l_max).float().mean().item()


def test_heuristic_tracks_in_the_paper_scenario():
    env = make(num_envs=1, max_steps=500)
    td = env.rollout(500, HeuristicTracker(env))
    assert td.shape[-1] == 500 and not td["next", "terminated"].any(), "no collision, no exit"
    assert _within_fraction(td) >= 0.8
    # the team stays connected and spaced
    assert (td["next", "info", "lambda2"] > 0).float().mean().item() >= 0.95
    assert td["next", "agents", "info", "min_dist_teammate"].min().item() >= 1.0
    # a do-nothing baseline does not: the test can fail
    idle = make(num_envs=1, max_steps=500).rollout(500, Const(torch.zeros(2, 2)))
    assert _within_fraction(idle) < 0.2


@pytest.mark.parametrize("n_agents", [1, 4])
def test_heuristic_scales_to_other_team_sizes(n_agents):
    env = make(num_envs=1, n_agents=n_agents, max_steps=300)
    td = env.rollout(300, HeuristicTracker(env))
    assert not td["next", "terminated"].any()
    assert _within_fraction(td) >= 0.7


def test_heuristic_captures_in_training_mode():
    env = AUVTrackingEnv(train_cfg(max_steps=300), num_envs=8, seed=0)
    td = env.rollout(300, HeuristicTracker(env), break_when_any_done=False)
    caps = td["next", "info", "captures"].amax(-2).sum().item()
    assert caps >= 8 * 3
    assert td["next", "terminated"].float().mean().item() < 0.01


def test_heuristic_uses_only_observations():
    env = make(num_envs=2, target=TargetConfig(motion="static"))
    td = env.reset()
    act = HeuristicTracker(env).act(td["agents", "observation"])
    assert act.shape == (2, 2, 2) and act.abs().max().item() <= 1.0


def test_residual_action_mode_corrects_the_tracker():
    """``action_mode=residual``: a zero action is the tracker's action, a non-zero one moves it."""
    from dataclasses import replace

    base = make(num_envs=3, max_steps=100).config
    resid = replace(base, action_mode="residual", residual_scale=0.5)
    direct = AUVTrackingEnv(base, num_envs=3, seed=4)
    direct_td = direct.rollout(100, HeuristicTracker(direct))
    zero_td = AUVTrackingEnv(resid, num_envs=3, seed=4).rollout(100, Const(torch.zeros(2, 2)))
    pose = ("next", "agents", "info", "pose")
    torch.testing.assert_close(zero_td[pose], direct_td[pose], rtol=0, atol=0)
    # full-reverse corrections on top of the tracker: the applied surge is tracker - 0.5
    push = AUVTrackingEnv(resid, num_envs=3, seed=4).rollout(100, Const(torch.full((2, 2), -1.0)))
    assert (push[pose] - direct_td[pose]).abs().max() > 1.0
