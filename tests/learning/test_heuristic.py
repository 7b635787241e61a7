"""The scripted tracker keeps an AUV within the target distance most of the time."""

from __future__ import annotations

import pytest
import torch

from tests.helpers import Const, make, train_cfg
from uwmarl.envs import AUVTrackingEnv, HeuristicTracker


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
