"""n-step critic targets: the stored transitions against a per-sample reference loop, and the
target TorchRL's TD0 estimator builds from them (gamma^k on the bootstrap)."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict

from uwmarl.keys import ACTION, DONE, OBS, REWARD, TERMINATED
from uwmarl.rl.learner import STEPS, OffPolicyLearner, n_step_batch
from uwmarl.utils import ConfigError

B, T, N, D = 3, 9, 2, 4


def collector_batch(seed: int) -> TensorDict:
    g = torch.Generator().manual_seed(seed)
    done = torch.rand(B, T, 1, 1, generator=g) < 0.2  # the root flag, copied to every agent
    term = done & (torch.rand(B, T, 1, 1, generator=g) < 0.5)  # some ends are truncations
    return TensorDict({
        OBS: torch.randn(B, T, N, D, generator=g),
        ACTION: torch.rand(B, T, N, 2, generator=g) * 2 - 1,
        ("next", *OBS): torch.randn(B, T, N, D, generator=g),
        ("next", *REWARD): torch.randn(B, T, N, 1, generator=g),
        ("next", *DONE): done.expand(B, T, N, 1).clone(),
        ("next", *TERMINATED): term.expand(B, T, N, 1).clone(),
    }, [B, T])  # fmt: skip


def reference(td: TensorDict, b: int, t: int, n: int, gamma: float):
    """Sum rewards from t until n steps, a done, or the batch's end; return (R, k, last index)."""
    ret, k = torch.zeros(N, 1), 0
    for j in range(t, min(t + n, T)):
        ret = ret + gamma ** (j - t) * td.get(("next", *REWARD))[b, j]
        k += 1
        if bool(td.get(("next", *DONE))[b, j, 0, 0]):
            break
    return ret, k, t + k - 1


@pytest.mark.parametrize("n", [1, 2, 3, 5, 20])
@pytest.mark.parametrize("seed", [0, 1])
def test_n_step_transitions_match_a_per_sample_loop(n, seed):
    td, gamma = collector_batch(seed), 0.9
    out = n_step_batch(td, n=n, gamma=gamma)
    for b in range(B):
        for t in range(T):
            ret, k, last = reference(td, b, t, n, gamma)
            torch.testing.assert_close(out.get(("next", *REWARD))[b, t], ret, rtol=1e-6, atol=1e-6)
            assert (out[STEPS][b, t] == k).all()
            for key in (("next", *OBS), ("next", *DONE), ("next", *TERMINATED)):
                assert torch.equal(out[key][b, t], td[key][b, last]), (key, b, t)
            assert torch.equal(out[OBS][b, t], td[OBS][b, t])
            assert torch.equal(out[ACTION][b, t], td[ACTION][b, t])


def test_one_step_is_the_collector_batch():
    td = collector_batch(3)
    out = n_step_batch(td, n=1, gamma=0.99)
    for key in (("next", *REWARD), ("next", *OBS), ("next", *TERMINATED)):
        assert torch.equal(out[key], td[key])
    assert (out[STEPS] == 1).all()


def learner(n_step: int) -> OffPolicyLearner:
    from torchrl.data import Bounded

    spec = Bounded(-1.0, 1.0, shape=(N, 2))
    return OffPolicyLearner(
        obs_dim=D, action_spec=spec, n_agents=N, centralised=True, team_critic=False,
        share_actor_params=False, hidden=16, depth=1, lr=1e-3, gamma=0.9, tau=0.01, alpha=0.2,
        alpha_auto=False, target_entropy=None, buffer_size=100, batch_size=8,
        updates_per_frame=0.0, warmup_frames=0, grad_clip=None, reward_scale=1.0,
        loss_function="l2", n_step=n_step)  # fmt: skip


def test_td0_target_discounts_the_bootstrap_by_gamma_to_the_k():
    """y = R + gamma^k (1 - terminated) V': the learner's estimator reads ``STEPS``."""
    out = n_step_batch(collector_batch(4), n=3, gamma=0.9).reshape(-1)
    est = learner(3).loss.value_estimator
    v_next = torch.randn(out.shape[0], N, 1)
    key = est.tensor_keys.value
    out.set(("next", *((key,) if isinstance(key, str) else key)), v_next)  # V(x_{t+k})
    y = est.value_estimate(out.clone())
    k = out[STEPS]
    alive = (~out.get(("next", *TERMINATED))).float()
    torch.testing.assert_close(y, out.get(("next", *REWARD)) + 0.9**k * alive * v_next)


def test_n_step_below_one_is_a_config_error():
    with pytest.raises(ConfigError, match="algorithm.n_step=0"):
        learner(0)
