"""The scripted tracker is a policy of the observation alone, and ``action_mode=residual`` adds
the policy's action to it."""

from __future__ import annotations

import torch

from tests.helpers import Const, make
from uwmarl.envs import AUVTrackingEnv, HeuristicTracker
from uwmarl.envs.config import TargetConfig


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
