"""The scripted tracker is a policy of the observation alone, and ``action_mode=residual`` adds
the policy's action to it."""

from __future__ import annotations

import torch
from tensordict import TensorDict

from tests.helpers import Const, make, train_cfg
from uwmarl.envs import AUVTrackingEnv, HeuristicTracker
from uwmarl.envs.config import SourceConfig


def _bare(obs: torch.Tensor) -> TensorDict:
    """A TensorDict that holds ``("agents", "observation")`` and nothing else."""
    b, n = obs.shape[:2]
    agents = TensorDict({"observation": obs.clone()}, batch_size=(b, n))
    return TensorDict({"agents": agents}, batch_size=(b,))


def _forge(td: TensorDict) -> TensorDict:
    """``td`` with every entry but the observation replaced: another true target position, other
    poses, state, distances, rewards and done flags (the hidden state a tracker must not read)."""
    g = torch.Generator().manual_seed(5)
    out = td.clone()
    for key in out.keys(True, True):
        if key == ("agents", "observation"):
            continue
        v = out.get(key)
        if v.dtype == torch.bool:
            out.set(key, ~v)
        elif v.is_floating_point():
            out.set(key, v + 10.0 * torch.randn(v.shape, generator=g, dtype=v.dtype) + 3.0)
        else:
            out.set(key, v + 7)
    return out


def test_heuristic_uses_only_observations():
    """The tracker's action is a function of ``("agents", "observation")`` alone: the same
    observation gives the same action whatever else the tensordict holds (nothing at all, or
    forged hidden state), whatever state the env it was built from has moved on to, and from a
    tracker built on another env (other seed, other starts and target); a changed observation
    changes it."""
    # random starts, a moving target, and a noisy broadcast estimate: the true target position is
    # hidden state the observation does not hold
    cfg = train_cfg(max_steps=60, source=SourceConfig(kind="noisy", noise_std_m=1.0))
    env = AUVTrackingEnv(cfg, num_envs=4, seed=0)
    tracker = HeuristicTracker(env)
    td = env.rollout(10, tracker, break_when_any_done=False)[..., -1]["next"]  # mid-episode
    obs = td["agents", "observation"].clone()
    want = tracker(td.clone())["agents", "action"]
    assert want.shape == (4, 2, 2) and want.abs().max().item() <= 1.0
    # nothing but the observation: the same action, and the tracker adds only the action
    bare = tracker(_bare(obs))
    assert set(bare.keys(True, True)) == {("agents", "observation"), ("agents", "action")}
    assert torch.equal(bare["agents", "action"], want)
    # every hidden entry forged (true target position, poses, state, ...): the same action
    forged = _forge(td)
    assert not torch.equal(forged["info", "target_position"], td["info", "target_position"])
    assert torch.equal(tracker(forged)["agents", "action"], want)
    # the env's own state moves on (30 more steps): the same observation, the same action
    env.rollout(30, tracker, break_when_any_done=False)
    assert torch.equal(tracker(_bare(obs))["agents", "action"], want)
    # a tracker built on an env in another state (other seed: other starts and target)
    other = AUVTrackingEnv(cfg, num_envs=4, seed=99)
    assert not torch.equal(other.reset()["state"], td["state"])
    assert torch.equal(HeuristicTracker(other)(_bare(obs))["agents", "action"], want)
    # and it does read the observation: a mirrored target estimate changes the action
    moved = obs.clone()
    moved[..., env.obs_layout["target"].start : env.obs_layout["target"].start + 2] *= -1
    assert not torch.equal(tracker(_bare(moved))["agents", "action"], want)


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
