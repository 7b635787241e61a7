"""``algorithm.fast_update``: the stacked networks compute what TorchRL's MultiAgentMLP computes
from the same initial weights, and a fixed-seed run of the fast update gives the default update's
losses and parameters to float rounding."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import MultiAgentMLP

from uwmarl.keys import ACTION, DONE, OBS, Q_VALUE, REWARD, TERMINATED
from uwmarl.rl.learner import OffPolicyLearner
from uwmarl.rl.nets import StackedMLP


@pytest.mark.parametrize("centralised", [False, True])
@pytest.mark.parametrize("share", [False, True])
@pytest.mark.parametrize("n_agents", [1, 3])
@pytest.mark.parametrize("batch", [(5,), (4, 3)])
def test_stacked_mlp_is_multiagent_mlp(centralised, share, n_agents, batch):
    kw = dict(n_agent_inputs=7, n_agent_outputs=3, n_agents=n_agents, centralised=centralised,
              share_params=share, depth=2, num_cells=16, activation_class=nn.ReLU)  # fmt: skip
    torch.manual_seed(0)
    ref = MultiAgentMLP(**kw)
    torch.manual_seed(0)
    fast = StackedMLP(**kw)
    x = torch.randn(*batch, n_agents, 7)
    y_ref, y = ref(x), fast(x)
    assert y.shape == y_ref.shape == (*batch, n_agents, 3)
    torch.testing.assert_close(y, y_ref, rtol=1e-6, atol=1e-6)
    if centralised and share:  # a team network: every agent reads the same output
        assert torch.equal(y[..., 0, :], y[..., -1, :])


def make_learner(fast: bool, *, team: bool = False, compile: bool = False,
                 precision: str = "highest", **critic_kw) -> OffPolicyLearner:
    spec = Bounded(-1.0, 1.0, shape=(2, 2))
    kw = {"centralised": True, "share_actor_params": False} | critic_kw
    return OffPolicyLearner(
        obs_dim=6, action_spec=spec, n_agents=2, team_critic=team,
        hidden=32, depth=2, lr=1e-3, gamma=0.99, tau=0.01, alpha=0.2,
        alpha_auto=True, target_entropy=None, buffer_size=1000, batch_size=64,
        updates_per_frame=0.0, warmup_frames=0, grad_clip=1.0, reward_scale=0.1,
        loss_function="l2", fast_update=fast, compile=compile,
        matmul_precision=precision, **kw)  # fmt: skip


def transitions(n: int = 500) -> TensorDict:
    g = torch.Generator().manual_seed(1)
    done = torch.rand(n, 1, 1, generator=g) < 0.05
    return TensorDict({
        OBS: torch.randn(n, 2, 6, generator=g),
        ACTION: torch.rand(n, 2, 2, generator=g) * 2 - 1,
        ("next", *OBS): torch.randn(n, 2, 6, generator=g),
        ("next", *REWARD): torch.randn(n, 2, 1, generator=g),
        ("next", *DONE): done.expand(n, 2, 1).clone(),
        ("next", *TERMINATED): done.expand(n, 2, 1).clone(),
    }, [n])  # fmt: skip


def fixed_seed_run(n_updates: int, **learner_kw):
    """(logged losses per update, the critics' parameters, the learner) of a fixed-seed run."""
    torch.manual_seed(0)
    learner = make_learner(**learner_kw)
    learner.buffer.extend(transitions())
    torch.manual_seed(1)
    logs = [learner.update() for _ in range(n_updates)]
    params = learner.loss.qvalue_network_params.flatten_keys(".")
    return logs, [v.detach().clone() for v in params.values()], learner


@pytest.mark.parametrize("team", [False, True])
def test_fast_update_gives_the_default_updates_losses(team):
    (logs0, p0, l0), (logs1, p1, l1) = (fixed_seed_run(25, fast=f, team=team)
                                        for f in (False, True))
    for a, b in zip(logs0, logs1):
        for k in a:
            assert b[k] == pytest.approx(a[k], rel=1e-4, abs=1e-6), k
    for a, b in zip(p0, p1):  # MultiAgentMLP's layout and order (a shared net: one leading 1)
        torch.testing.assert_close(b.reshape(a.shape), a, rtol=1e-4, atol=1e-5)
    obs = transitions(8).get(OBS)
    loc0 = l0.actor(TensorDict({OBS: obs}, [8])).get(("agents", "loc"))
    loc1 = l1.actor(TensorDict({OBS: obs}, [8])).get(("agents", "loc"))
    torch.testing.assert_close(loc1, loc0, rtol=1e-4, atol=1e-5)


def test_fast_update_samples_the_buffers_rows():
    """The direct draw is the buffer sampler's draw: the same rows for the same RNG state."""
    learner = make_learner(True)
    learner.buffer.extend(transitions())
    torch.manual_seed(3)
    fast = learner.sample()
    learner.fast_update = False
    torch.manual_seed(3)
    stock = learner.sample()
    assert (fast == stock).all()


def test_fast_update_checkpoint_round_trip():
    torch.manual_seed(0)
    a = make_learner(True)
    a.buffer.extend(transitions())
    for _ in range(3):
        a.update()
    b = make_learner(True)
    b.load_state_dict(a.state_dict())
    obs = transitions(8).get(OBS)
    la = a.actor(TensorDict({OBS: obs}, [8])).get(("agents", "loc"))
    lb = b.actor(TensorDict({OBS: obs}, [8])).get(("agents", "loc"))
    assert torch.equal(la, lb)
    torch.manual_seed(5)
    ra = a.update()
    torch.manual_seed(5)
    rb = b.update()
    assert ra == rb


@pytest.mark.slow  # compiling SACLoss's forward and backward takes about a minute on a CPU
@pytest.mark.parametrize("fast", [False, True])
def test_compiled_update_gives_the_eager_losses(fast):
    """``algorithm.compile``: a fixed-seed run gives the eager run's losses and parameters within
    float tolerance."""
    (logs0, p0, _), (logs1, p1, _) = (fixed_seed_run(10, fast=fast, compile=c)
                                      for c in (False, True))
    for a, b in zip(logs0, logs1):
        for k in a:
            assert b[k] == pytest.approx(a[k], rel=1e-4, abs=1e-5), k
    for a, b in zip(p0, p1):
        torch.testing.assert_close(b, a, rtol=1e-4, atol=1e-5)


def test_compile_failure_is_a_one_line_error(monkeypatch):
    """A compiler failure on the first update names the switch, without a traceback."""
    from torch._dynamo.exc import TorchDynamoException

    from uwmarl.utils import ConfigError

    def failing_compile(fn, **kwargs):
        def run(*args):
            raise TorchDynamoException("backend exploded\nsecond line")
        return run

    monkeypatch.setattr(torch, "compile", failing_compile)
    learner = make_learner(True, compile=True)
    learner.buffer.extend(transitions())
    with pytest.raises(ConfigError) as err:
        learner.update()
    msg = str(err.value)
    assert "\n" not in msg and "algorithm.compile=true" in msg and "backend exploded" in msg
    assert "algorithm.compile=false" in msg


def test_ppo_refuses_the_compiled_update():
    from uwmarl.rl.config import AlgorithmConfig
    from uwmarl.rl.registry import build_learner
    from uwmarl.utils import ConfigError

    with pytest.raises(ConfigError, match="algorithm.compile=true"):
        build_learner(AlgorithmConfig(name="ppo", n_agents=1, compile=True), obs_dim=6,
                      action_spec=Bounded(-1.0, 1.0, shape=(1, 2)), n_agents=1)


def _bf16_matmuls() -> bool:
    """Whether ``medium`` changes float32 products here (oneDNN with bfloat16 on this CPU): the
    gradients of a small MLP, forward and backward, as in an update (some CPUs round only the
    backward's products)."""
    from uwmarl.utils import matmul_precision

    def grads() -> list[torch.Tensor]:
        g = torch.Generator().manual_seed(0)
        w1, w2 = (torch.randn(128, 70, generator=g).requires_grad_(),
                  torch.randn(1, 128, generator=g).requires_grad_())  # fmt: skip
        x = torch.randn(256, 70, generator=g)
        torch.relu(x @ w1.T).matmul(w2.T).square().mean().backward()
        return [w1.grad, w2.grad]

    exact = grads()
    with matmul_precision("medium"):
        return any(not torch.equal(a, b) for a, b in zip(grads(), exact))


@pytest.mark.parametrize("fast", [False, True])
def test_medium_matmul_precision_stays_within_bfloat16_rounding(fast):
    """``algorithm.matmul_precision=medium``: the update's products in bfloat16 (where this CPU
    has them) give the exact run's losses within bfloat16 rounding; the process's own precision
    is left as it was."""
    before = torch.get_float32_matmul_precision()
    (logs0, p0, _), (logs1, p1, _) = (fixed_seed_run(10, fast=fast, precision=p)
                                      for p in ("highest", "medium"))
    assert torch.get_float32_matmul_precision() == before
    for a, b in zip(logs0, logs1):
        for k in ("loss/qvalue", "loss/actor", "loss/entropy"):
            assert b[k] == pytest.approx(a[k], rel=5e-2, abs=1e-2), k
    for a, b in zip(p0, p1):
        torch.testing.assert_close(b, a, rtol=5e-2, atol=1e-2)
    differs = any(a != b for x, y in zip(logs0, logs1) for a, b in zip(x.values(), y.values()))
    assert differs == _bf16_matmuls()  # applied where the hardware has it, a no-op elsewhere


def test_matmul_precision_is_checked():
    from uwmarl.utils import ConfigError

    with pytest.raises(ConfigError, match="algorithm.matmul_precision='bf16': must be one of"):
        make_learner(True, precision="bf16")


def test_direct_write_is_the_librarys_write_without_from_any(monkeypatch):
    """The fast networks' wrappers write what TensorDictModule writes (same keys, the same
    tensors), without passing each output through ``TensorDict.from_any``; an output the direct
    path does not handle (a fresh output TensorDict) still goes through the library's writer."""
    torch.manual_seed(0)
    fast, stock = make_learner(True), make_learner(False)
    td = transitions(8)
    calls = []
    original = TensorDict.from_any.__func__

    def counted(cls, obj, **kw):
        calls.append(obj)
        return original(cls, obj, **kw)

    monkeypatch.setattr(TensorDict, "from_any", classmethod(counted))
    for net in (fast.actor, fast.qvalue):
        out = net(td.clone())
        assert calls == []
        module = net.module[0] if net is fast.actor else net  # the actor's parameter module
        outputs = [out.get(k) for k in module.out_keys]
        lib = TensorDictModule._write_to_tensordict(module, td.clone(), outputs)  # the library's
        assert len(calls) == len(module.out_keys)
        for k in module.out_keys:
            assert out.get(k) is lib.get(k)
        calls.clear()
    assert stock.qvalue(td.clone()) is not None and len(calls) == 1  # TorchRL's writer: from_any
    calls.clear()
    module = fast.qvalue
    fresh = module._write_to_tensordict(td.clone(), [torch.zeros(8, 2, 1)], TensorDict())
    assert len(calls) == 1 and Q_VALUE in fresh.keys(True)


@pytest.mark.parametrize("centralised", [False, True])
@pytest.mark.parametrize("share", [False, True])
@pytest.mark.parametrize("n_agents", [1, 3])
@pytest.mark.parametrize("batch", [(5,), (4, 3)])
def test_members_forward_is_each_members_own_call(centralised, share, n_agents, batch):
    """Member-stacked weights (as SACLoss stacks its twins): one call gives, at index e, what
    member e's own weights give on member e's input."""
    kw = dict(n_agent_inputs=7, n_agent_outputs=3, n_agents=n_agents, centralised=centralised,
              share_params=share, depth=2, num_cells=16, activation_class=nn.ReLU)  # fmt: skip
    torch.manual_seed(0)
    nets = [StackedMLP(**kw) for _ in range(3)]
    members = torch.stack([TensorDict.from_module(m) for m in nets]).detach()
    x = torch.randn(3, *batch, n_agents, 7)
    params = [(members.get(f"weight_{i}"), members.get(f"bias_{i}")) for i in range(3)]
    y = StackedMLP(**kw).members_forward(x, params)
    assert y.shape == (3, *batch, n_agents, 3)
    for e, net in enumerate(nets):
        torch.testing.assert_close(y[e], net(x[e]), rtol=1e-6, atol=1e-6)


#: the critic forms the fused call serves: MASAC's per-AUV centralised critics, its ego-ordered
#: shared critic with own-action gradients (the recipes'), the same reading only its own
#: observation and every action (critic_mate_obs=false), ISAC's per-AUV and shared critics
CRITICS = {
    "centralised": {},
    "ego shared": {"share_actor_params": True, "share_critic_params": True,
                   "actor_own_critic": True},
    "ego shared, own observation": {"share_actor_params": True, "share_critic_params": True,
                                    "actor_own_critic": True, "critic_mate_obs": False},
    "decentralised": {"centralised": False},
    "decentralised shared": {"centralised": False, "share_critic_params": True},
}


@pytest.mark.parametrize("critic", list(CRITICS))
def test_fused_critics_give_the_fast_updates_losses(critic, monkeypatch):
    """``algorithm.fused_critics``: a fixed-seed run gives the fast update's losses and
    parameters to float rounding (the twins' products are batched differently), and its critic
    calls do run as one member-stacked call (three per update: target, critic loss, actor loss)."""
    calls = {False: 0, True: 0}
    fused = False
    original = StackedMLP.members_forward

    def counted(self, x, params=None):
        calls[fused] += 1
        return original(self, x, params)

    monkeypatch.setattr(StackedMLP, "members_forward", counted)
    runs = []
    for fused in (False, True):
        runs.append(fixed_seed_run(25, fast=True, fused_critics=fused, **CRITICS[critic]))
    (logs0, p0, _), (logs1, p1, _) = runs
    assert calls == {False: 0, True: 3 * 25}
    for a, b in zip(logs0, logs1):
        for k in a:
            assert b[k] == pytest.approx(a[k], rel=1e-4, abs=1e-6), k
    for a, b in zip(p0, p1):
        torch.testing.assert_close(b, a, rtol=1e-4, atol=1e-5)


def test_fused_critics_checkpoints_load_into_the_fast_update():
    torch.manual_seed(0)
    a = make_learner(True, fused_critics=True)
    a.buffer.extend(transitions())
    for _ in range(3):
        a.update()
    b = make_learner(True)
    b.load_state_dict(a.state_dict())
    td = transitions(8)
    qa = a.loss._vmap_qnetworkN0(td.clone(), a.loss.qvalue_network_params).get(Q_VALUE)
    qb = b.loss._vmap_qnetworkN0(td.clone(), b.loss.qvalue_network_params).get(Q_VALUE)
    assert qa.shape == qb.shape == (2, 8, 2, 1)  # (twins, batch, agents, 1)
    torch.testing.assert_close(qa, qb, rtol=1e-6, atol=1e-6)


def test_fused_critics_need_the_fast_update():
    from uwmarl.rl.config import AlgorithmConfig
    from uwmarl.rl.learner import validate_algorithm
    from uwmarl.utils import ConfigError

    with pytest.raises(ConfigError, match="needs algorithm.fast_update=true"):
        make_learner(False, fused_critics=True)
    with pytest.raises(ConfigError, match="algorithm.fused_critics=true"):
        validate_algorithm(AlgorithmConfig(fused_critics=True))



def test_ppo_trains_the_same_with_the_sac_familys_fused_critics():
    """A recipe that fuses the SAC family's twin critics (``recipe=scratch_v9``) runs PPO too:
    PPO has no twin critics, so its learner is built and trained exactly as without the switch
    (as with ``fast_update``)."""
    from uwmarl.envs import AUVTrackingEnv, EnvConfig
    from uwmarl.rl.checkpoint import spec_sizes
    from uwmarl.rl.config import AlgorithmConfig
    from uwmarl.rl.registry import build_learner

    states = []
    for fused in (False, True):
        env = AUVTrackingEnv(EnvConfig(n_agents=1, random_start=True), num_envs=4, seed=1)
        obs_dim, spec = spec_sizes(env)
        torch.manual_seed(0)
        params = AlgorithmConfig(name="ppo", n_agents=1, hidden=16, batch_size=8, ppo_epochs=1,
                                 fast_update=True, fused_critics=fused)  # fmt: skip
        learner = build_learner(params, obs_dim=obs_dim, action_spec=spec, n_agents=1)
        with torch.no_grad():
            td = env.rollout(8, learner.actor, break_when_any_done=False)
        learner.observe(td)
        assert learner.updates > 0  # it trained
        states.append({k: v.clone() for k, v in learner.state_dict()["loss"].items()})
    assert states[0].keys() == states[1].keys()
    for k in states[0]:
        assert torch.equal(states[0][k], states[1][k]), k
