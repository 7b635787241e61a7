"""The env's randomness is its own generator: same seed, same rollout; the global RNG untouched."""

from __future__ import annotations

import torch

from tests.helpers import train_cfg
from uwmarl.envs import AUVTrackingEnv


def _actions(b, n, steps, seed):
    g = torch.Generator().manual_seed(seed)
    return 2 * torch.rand(steps, b, n, 2, generator=g) - 1


def _run(env, acts):
    td = env.reset()
    outs = []
    for a in acts:
        td.set(("agents", "action"), a)
        td = env.step(td)
        outs.append(td["next"].clone())
        td = env.step_mdp(td) if hasattr(env, "step_mdp") else td["next"]
    return torch.stack(outs)


def test_same_seed_same_rollout_and_no_global_rng():
    cfg = train_cfg(n_agents=3)
    acts = _actions(4, 3, 30, seed=1)
    state = torch.get_rng_state()
    a = _run(AUVTrackingEnv(cfg, num_envs=4, seed=7), acts)
    assert torch.equal(torch.get_rng_state(), state), "the env must not touch the global RNG"
    b = _run(AUVTrackingEnv(cfg, num_envs=4, seed=7), acts)
    c = _run(AUVTrackingEnv(cfg, num_envs=4, seed=8), acts)
    assert (a == b).all()
    assert not torch.equal(a["state"], c["state"])
    env = AUVTrackingEnv(cfg, num_envs=4, seed=7)
    env.set_seed(7)
    assert (_run(env, acts) == a).all()
