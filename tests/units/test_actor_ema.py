"""``algorithm.actor_ema``: the deployed policy is the Polyak average of the learned actor's
weights (the closed-form recursion over the recorded trajectory), training is bit-identical with
or without it, it survives a checkpoint round trip, and the suite deploys it."""

from __future__ import annotations

import pytest
import torch
from torchrl.data import Bounded

from tests.helpers import compose, train_kwargs
from tests.units.test_fast_update import transitions
from uwmarl.rl.learner import OffPolicyLearner


def make_learner(ema: float | None, fast: bool = False) -> OffPolicyLearner:
    return OffPolicyLearner(
        obs_dim=6, action_spec=Bounded(-1.0, 1.0, shape=(2, 2)), n_agents=2, centralised=True,
        team_critic=False, share_actor_params=False, hidden=32, depth=2, lr=1e-3, gamma=0.99,
        tau=0.01, alpha=0.2, alpha_auto=True, target_entropy=None, buffer_size=1000,
        batch_size=64, updates_per_frame=0.0, warmup_frames=0, grad_clip=1.0, reward_scale=0.1,
        loss_function="l2", fast_update=fast, actor_ema=ema)  # fmt: skip


def _weights(module) -> list[torch.Tensor]:
    return [p.detach().clone() for p in module.parameters()]


@pytest.mark.parametrize("fast", [False, True])
def test_policy_is_the_polyak_average_and_training_is_unchanged(fast):
    rate, runs = 0.2, {}
    for ema in (None, rate):
        torch.manual_seed(0)
        learner = make_learner(ema, fast)
        learner.buffer.extend(transitions())
        torch.manual_seed(1)
        trajectory = [_weights(learner.actor)]
        for _ in range(12):
            learner.update()
            trajectory.append(_weights(learner.actor))
        runs[ema] = learner, trajectory
    (plain, t0), (averaged, t1) = runs[None], runs[rate]
    assert plain.policy is plain.actor and averaged.policy is not averaged.actor
    for a, b in zip(t0[-1], t1[-1]):  # the learned actor: the same with or without the average
        assert torch.equal(a, b)
    expected = t1[0]
    for w in t1[1:]:
        expected = [(1 - rate) * e + rate * x for e, x in zip(expected, w)]
    got = _weights(averaged.policy)
    assert any(not torch.allclose(g, w) for g, w in zip(got, t1[-1]))  # it lags the actor
    for g, e in zip(got, expected):
        torch.testing.assert_close(g, e, rtol=1e-5, atol=1e-6)
    assert not any(p.requires_grad for p in averaged.policy.parameters())

    fresh = make_learner(rate, fast)
    fresh.load_state_dict(averaged.state_dict())
    for a, b in zip(_weights(fresh.policy), got):
        assert torch.equal(a, b)


def test_the_suite_deploys_the_average(tmp_path):
    from uwmarl.envs import AUVTrackingEnv
    from uwmarl.rl.checkpoint import CHECKPOINT, load_checkpoint
    from uwmarl.rl.suite import checkpoint_policy_under_test
    from uwmarl.rl.train import train

    cfg = compose("train.epochs=1", "train.eval_every=1", "algorithm.actor_ema=0.05")
    kw = train_kwargs(cfg, tmp_path)
    train(**kw)
    saved = load_checkpoint(tmp_path / CHECKPOINT)["learner"]["policy"]
    deployed = checkpoint_policy_under_test(tmp_path / CHECKPOINT).make(
        AUVTrackingEnv(kw["env_cfg"], num_envs=2, seed=0))
    learned = dict(deployed.state_dict())
    assert learned.keys() == saved.keys()
    assert all(torch.equal(learned[k], v) for k, v in saved.items())
    actor = _weights(make_learner_like(kw, tmp_path).actor)
    assert any(not torch.equal(a, d) for a, d in zip(actor, _weights(deployed)))
    # actor=learned: the trained actor of the same checkpoint, under its own label
    learned_pol = checkpoint_policy_under_test(tmp_path / CHECKPOINT, actor="learned")
    net = learned_pol.make(AUVTrackingEnv(kw["env_cfg"], num_envs=2, seed=0))
    assert learned_pol.label == "masac (learned)"
    assert all(torch.equal(a, b) for a, b in zip(actor, _weights(net)))


def make_learner_like(kw: dict, run) -> OffPolicyLearner:
    """The learner of a training run's checkpoint, networks loaded."""
    from uwmarl.envs import AUVTrackingEnv
    from uwmarl.rl.checkpoint import CHECKPOINT, load_checkpoint, spec_sizes
    from uwmarl.rl.registry import build_learner

    obs_dim, spec = spec_sizes(AUVTrackingEnv(kw["env_cfg"], num_envs=1, seed=0))
    learner = build_learner(kw["algorithm"], obs_dim=obs_dim, action_spec=spec,
                            n_agents=kw["env_cfg"].n_agents)  # fmt: skip
    learner.load_policy_state(load_checkpoint(run / CHECKPOINT)["learner"])
    return learner


def test_actor_choice_errors_name_the_key():
    from uwmarl.rl.suite import named_policy_under_test
    from uwmarl.utils import ConfigError

    with pytest.raises(ConfigError, match=r"^actor='best': use deployed or learned$"):
        named_policy_under_test("checkpoint", "x.pt", 2, actor="best")
    with pytest.raises(ConfigError, match=r"actor='learned' picks .*\(policy='heuristic'\)"):
        named_policy_under_test("heuristic", None, 2, actor="learned")


def test_ppo_deploys_an_average_and_trains_unchanged(tmp_path, monkeypatch):
    """PPO with ``algorithm.actor_ema``: the actor that collects and trains is bit for bit the
    one without the average, the average steps once per PPO update, and the checkpoint's
    deployed policy is the average (a recipe setting it runs every algorithm of Figs 6-7)."""
    from uwmarl.envs import AUVTrackingEnv
    from uwmarl.rl.checkpoint import CHECKPOINT, load_checkpoint
    from uwmarl.rl.learner import PolicyAverage
    from uwmarl.rl.suite import checkpoint_policy_under_test
    from uwmarl.rl.train import train

    steps = []
    real_step = PolicyAverage.step
    monkeypatch.setattr(PolicyAverage, "step", lambda self: (steps.append(1), real_step(self)))
    states = {}
    for ema in (None, 0.05):
        extra = () if ema is None else (f"algorithm.actor_ema={ema}",)
        cfg = compose("algorithm=ppo", "train.epochs=1", "train.eval_every=0", *extra)
        out = tmp_path / str(ema)
        train(**train_kwargs(cfg, out))
        states[ema] = load_checkpoint(out / CHECKPOINT)["learner"]
    plain, averaged = states[None], states[0.05]
    assert plain["loss"].keys() == averaged["loss"].keys()
    assert all(torch.equal(plain["loss"][k], averaged["loss"][k]) for k in plain["loss"])
    assert "policy" not in plain and len(steps) == averaged["counters"]["updates"] > 0
    deployed = checkpoint_policy_under_test(tmp_path / "0.05" / CHECKPOINT)
    learned = checkpoint_policy_under_test(tmp_path / "0.05" / CHECKPOINT, actor="learned")
    assert learned.label == "ppo (learned)" and deployed.label == "ppo"
    env_cfg = train_kwargs(cfg, tmp_path / "x")["env_cfg"]
    nets = [p.make(AUVTrackingEnv(env_cfg, num_envs=1, seed=0)) for p in (deployed, learned)]
    saved = averaged["policy"]
    assert all(torch.equal(dict(nets[0].state_dict())[k], v) for k, v in saved.items())
    assert any(not torch.equal(a, b) for a, b in zip(_weights(nets[0]), _weights(nets[1])))
