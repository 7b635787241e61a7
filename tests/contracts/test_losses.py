"""Loss contracts: each term sends gradient only to its own parameters; NaN in terminal
next-observations never reaches a loss."""

from __future__ import annotations

import pytest
import torch

from uwmarl.envs import AUVTrackingEnv, EnvConfig
from uwmarl.keys import OBS, TERMINATED
from uwmarl.rl.checkpoint import spec_sizes
from uwmarl.rl.config import AlgorithmConfig
from uwmarl.rl.learner import STORED_KEYS, prepare_batch
from uwmarl.rl.registry import build_learner
from uwmarl.utils import ConfigError

SAC_FAMILY = [("masac", 2), ("isac", 2), ("sac", 1)]


def _env(n: int, b: int = 8):
    torch.manual_seed(0)
    return AUVTrackingEnv(EnvConfig(n_agents=n, random_start=True), num_envs=b, seed=1)


def _batch(n: int, b: int = 8, t: int = 8):
    env = _env(n, b)
    return env, env.rollout(t, break_when_any_done=False)


def _ppo(t: int = 8):
    """A PPO learner and a rollout of its own actor (the loss needs the behaviour log-probs)."""
    env = _env(1)
    learner = _learner("ppo", 1, env, ppo_epochs=1)
    with torch.no_grad():
        td = env.rollout(t, learner.actor, break_when_any_done=False)
    return learner, td


def _learner(name: str, n: int, env, **kw):
    obs_dim, spec = spec_sizes(env)
    params = AlgorithmConfig(name=name, hidden=32, batch_size=16, buffer_size=256, **kw)
    return build_learner(params, obs_dim=obs_dim, action_spec=spec, n_agents=n)


def _groups(learner) -> dict[str, list[torch.Tensor]]:
    loss = learner.loss
    return {"actor": list(loss.actor_network_params.values(True, True)),
            "qvalue": list(loss.qvalue_network_params.values(True, True)),
            "alpha": [loss.log_alpha]}  # fmt: skip


@pytest.mark.parametrize("name, n", SAC_FAMILY)
@pytest.mark.parametrize("term, owner", [("loss_actor", "actor"), ("loss_qvalue", "qvalue"),
                                         ("loss_alpha", "alpha")])  # fmt: skip
def test_sac_term_moves_only_its_parameters(name, n, term, owner):
    env, td = _batch(n)
    learner = _learner(name, n, env, alpha_auto=True)
    batch = prepare_batch(td.reshape(-1).select(*STORED_KEYS), reward_scale=1e-3, team=False)
    groups = _groups(learner)
    params = [p for g in groups.values() for p in g]
    out = learner.losses(batch)
    grads = torch.autograd.grad(out[term], params, allow_unused=True)
    i = 0
    for group, ps in groups.items():
        for _ in ps:
            g = grads[i]
            i += 1
            nonzero = g is not None and bool(g.abs().sum() > 0)
            if group == owner:
                continue
            assert not nonzero, f"{term} moved {group} parameters"
    own = [grads[j] for j, p in enumerate(params) if any(p is q for q in groups[owner])]
    assert any(g is not None and bool(g.abs().sum() > 0) for g in own), f"{term} moved nothing"


@pytest.mark.parametrize("term, owner", [("loss_objective", "actor"), ("loss_critic", "critic")])
def test_ppo_term_moves_only_its_parameters(term, owner):
    learner, td = _ppo()
    batch = prepare_batch(td, reward_scale=1e-3, team=False)
    with torch.no_grad():
        learner.loss.value_estimator(batch, params=learner.loss.critic_network_params,
                                     target_params=learner.loss.target_critic_network_params)
    groups = {"actor": list(learner.loss.actor_network_params.values(True, True)),
              "critic": list(learner.loss.critic_network_params.values(True, True))}
    params = groups["actor"] + groups["critic"]
    out = learner.losses(batch.reshape(-1))
    grads = torch.autograd.grad(out[term], params, allow_unused=True)
    moved = {k: False for k in groups}
    for k, ps in groups.items():
        for p in ps:
            g = grads[next(j for j, q in enumerate(params) if q is p)]
            moved[k] |= g is not None and bool(g.abs().sum() > 0)
    assert moved[owner] and sum(moved.values()) == 1, moved


def _poison(td):
    """Mark half the transitions terminated and write NaN into their next observations."""
    flat = td.reshape(-1).clone()
    term = flat.get(("next", *TERMINATED)).clone()
    term[::2] = True
    flat.set(("next", *TERMINATED), term)
    flat.set(("next", "agents", "done"), term.clone())
    nxt = flat.get(("next", *OBS)).clone()
    nxt[::2] = float("nan")
    flat.set(("next", *OBS), nxt)
    return flat


@pytest.mark.parametrize("name, n", SAC_FAMILY)
def test_nan_terminal_next_obs_gives_finite_sac_losses(name, n):
    env, td = _batch(n)
    learner = _learner(name, n, env, alpha_auto=True)
    batch = prepare_batch(_poison(td).select(*STORED_KEYS), reward_scale=1e-3, team=False)
    out = learner.losses(batch)
    for k in ("loss_actor", "loss_qvalue", "loss_alpha"):
        assert torch.isfinite(out[k]), k
    # one full update through the optimisers stays finite too
    learner.buffer.extend(_poison(td).select(*STORED_KEYS))
    logs = learner.update()
    assert all(torch.isfinite(torch.tensor(v)) for v in logs.values())


def test_nan_terminal_next_obs_gives_finite_ppo_losses():
    learner, td = _ppo()
    poisoned = _poison(td).reshape(td.shape)
    logs = learner.observe(poisoned)
    assert logs and all(torch.isfinite(torch.tensor(v)) for v in logs.values())


def test_team_critic_outputs_one_value_per_team():
    """``team_critic=True``: both agents get the same value, a function of the joint input (agent
    1's action moves agent 0's value); the per-agent critic gives each agent its own."""
    env, td = _batch(2)
    learner = _learner("masac", 2, env, team_critic=True)
    inp = td.reshape(-1).select(OBS, ("agents", "action"))

    def q_of(module, batch):
        return module(batch.clone()).get(("agents", "state_action_value"))

    q = q_of(learner.qvalue, inp)
    assert torch.allclose(q[:, 0], q[:, 1])
    assert q[:, 0].std() > 0  # not a constant
    other = inp.clone()
    other.get(("agents", "action"))[:, 1] *= -1
    assert not torch.allclose(q_of(learner.qvalue, other)[:, 0], q[:, 0])
    own = q_of(_learner("masac", 2, env, team_critic=False).qvalue, inp)
    assert not torch.allclose(own[:, 0], own[:, 1])


@pytest.mark.parametrize("fast", [False, True])
@pytest.mark.parametrize("name", ["masac", "isac"])
def test_shared_critic_is_one_network_for_both_auvs(name, fast):
    """``share_critic_params=True``: one network for both AUVs, so swapping the two AUVs swaps
    their values, and the critics hold half the parameters of one network per AUV. MASAC's
    (centralised) reads every AUV's (o, a) with its own first, so AUV 1's action moves AUV 0's
    value; ISAC's reads each AUV's own pair, so it does not (a recipe that shares critics then
    runs every SAC-family algorithm)."""
    env, td = _batch(2)
    learner = _learner(name, 2, env, share_critic_params=True, fast_update=fast)
    inp = td.reshape(-1).select(OBS, ("agents", "action"))

    def q_of(batch):
        return learner.qvalue(batch.clone()).get(("agents", "state_action_value"))

    q = q_of(inp)
    assert not torch.allclose(q[:, 0], q[:, 1])
    swapped = inp.apply(lambda x: x.flip(1))  # AUV 0 <-> AUV 1
    torch.testing.assert_close(q_of(swapped), q.flip(1))
    other = inp.clone()
    other.get(("agents", "action"))[:, 1] *= -1
    assert (not torch.allclose(q_of(other)[:, 0], q[:, 0])) == (name == "masac")
    assert not torch.allclose(q_of(other)[:, 1], q[:, 1])
    n_shared = sum(p.numel() for p in learner.qvalue.parameters())
    n_own = sum(p.numel() for p in _learner(name, 2, env, fast_update=fast).qvalue.parameters())
    assert n_shared * 2 == n_own


@pytest.mark.parametrize("fast", [False, True])
def test_own_critic_routes_each_critic_gradient_to_its_own_action(fast):
    """``actor_own_critic=True``: the shared centralised critic's values are unchanged, but
    d Q_i / d a_j is zero for j != i (a team-mate's action is a constant in Q_i), while without
    the switch Q_0 pulls on AUV 1's action too; in the learner the losses are the same numbers
    and only the actor's gradient changes."""
    env, td = _batch(2)
    inp = td.reshape(-1).select(OBS, ("agents", "action"))

    def jac(learner):
        batch = inp.clone()
        a = batch.get(("agents", "action")).requires_grad_(True)
        q = learner.qvalue(batch).get(("agents", "state_action_value"))
        rows = [torch.autograd.grad(q[:, i].sum(), a, retain_graph=True)[0] for i in range(2)]
        return q.detach(), [[r[:, j].abs().sum() for j in range(2)] for r in rows]

    learners = {}
    for own in (False, True):
        torch.manual_seed(3)
        learners[own] = _learner("masac", 2, env, share_critic_params=True, fast_update=fast,
                                 share_actor_params=True, actor_own_critic=own)
    (q_all, g_all), (q_own, g_own) = jac(learners[False]), jac(learners[True])
    torch.testing.assert_close(q_own, q_all)
    for i in range(2):
        assert g_own[i][i] > 0 and g_all[i][i] > 0
        assert g_own[i][1 - i] == 0 and g_all[i][1 - i] > 0
    batch = prepare_batch(td.reshape(-1).select(*STORED_KEYS), reward_scale=1e-3, team=False)
    grads, losses = {}, {}
    for own, learner in learners.items():
        torch.manual_seed(4)  # the same action samples
        out = learner.losses(batch)
        losses[own] = {k: float(out[k].detach()) for k in ("loss_actor", "loss_qvalue")}
        actor = list(learner.loss.actor_network_params.values(True, True))
        grads[own] = torch.autograd.grad(out["loss_actor"], actor)
    assert losses[True] == pytest.approx(losses[False], rel=1e-6)
    assert not all(torch.allclose(a, b) for a, b in zip(grads[True], grads[False]))


def test_own_critic_needs_the_shared_centralised_critic():
    with pytest.raises(ConfigError, match="actor_own_critic.*share_critic_params"):
        _learner("masac", 2, _env(2), actor_own_critic=True)
    for name, n in (("isac", 2), ("sac", 1)):  # decentralised critics: routed so already,
        env, td = _batch(n)                     # the same update with or without the switch
        batch = prepare_batch(td.reshape(-1).select(*STORED_KEYS), reward_scale=1e-3,
                              team=False)  # fmt: skip
        grads = []
        for own in (False, True):
            torch.manual_seed(5)
            learner = _learner(name, n, env, share_critic_params=True, alpha_auto=True,
                               actor_own_critic=own)
            out = learner.losses(batch)
            params = [p for g in _groups(learner).values() for p in g]
            total = out["loss_actor"] + out["loss_qvalue"] + out["loss_alpha"]
            grads.append(torch.autograd.grad(total, params, allow_unused=True))
        for a, b in zip(*grads):
            assert (a is None and b is None) or torch.equal(a, b)


@pytest.mark.parametrize("fast", [False, True])
@pytest.mark.parametrize("n", [2, 3])
def test_critic_without_mate_observations_reads_own_observation_and_every_action(n, fast):
    """``critic_mate_obs=False``: Q_i(o_i, a_i, a_-i), one network shared by the AUVs. A
    team-mate's observation does not move Q_i, its action does, its own observation does;
    swapping two AUVs swaps their values (the team-mates' actions in AUV i's order); the
    network's input is D_obs + N A wide; with ``actor_own_critic`` only a_i's gradient is
    non-zero in Q_i; the stacked form computes the same values from the same seed."""
    env, td = _batch(n)
    obs_dim = spec_sizes(env)[0]
    inp = td.reshape(-1).select(OBS, ("agents", "action"))
    kw = {"share_critic_params": True, "share_actor_params": True, "actor_own_critic": True,
          "critic_mate_obs": False}
    torch.manual_seed(7)
    learner = _learner("masac", n, env, fast_update=fast, **kw)

    def q_of(batch):
        return learner.qvalue(batch.clone()).get(("agents", "state_action_value"))

    q = q_of(inp)
    moved = inp.clone()
    moved.get(OBS)[:, 1] += 1.0  # AUV 1's observation
    torch.testing.assert_close(q_of(moved)[:, 0], q[:, 0])
    assert not torch.allclose(q_of(moved)[:, 1], q[:, 1])
    acted = inp.clone()
    acted.get(("agents", "action"))[:, 1] *= -1  # AUV 1's action
    assert not torch.allclose(q_of(acted)[:, 0], q[:, 0])
    if n == 2:  # swapping the two AUVs swaps their values
        torch.testing.assert_close(q_of(inp.apply(lambda x: x.flip(1))), q.flip(1))
    first = next(iter(learner.qvalue.parameters()))
    assert obs_dim + 2 * n in first.shape and n * (obs_dim + 2) not in first.shape
    a = inp.clone().get(("agents", "action")).requires_grad_(True)
    batch = inp.clone()
    batch.set(("agents", "action"), a)
    qa = learner.qvalue(batch).get(("agents", "state_action_value"))
    g = torch.autograd.grad(qa[:, 0].sum(), a)[0]
    assert g[:, 0].abs().sum() > 0 and g[:, 1:].abs().sum() == 0
    torch.manual_seed(7)
    other = _learner("masac", n, env, fast_update=not fast, **kw)
    q_other = other.qvalue(inp.clone()).get(("agents", "state_action_value"))
    torch.testing.assert_close(q_other, q, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("kw", [{}, {"team_critic": True}])
def test_critic_without_mate_observations_needs_the_shared_centralised_critic(kw):
    """masac's per-AUV critics and its team critic read every observation and have no
    own-observation form: a one-line error naming the key, at the CLI's precheck and in the
    learner."""
    from uwmarl.rl.learner import validate_algorithm

    params = AlgorithmConfig(name="masac", critic_mate_obs=False, **kw)
    with pytest.raises(ConfigError, match="algorithm.critic_mate_obs=false"):
        validate_algorithm(params)
    with pytest.raises(ConfigError, match="algorithm.critic_mate_obs=false"):
        _learner("masac", 2, _env(2), critic_mate_obs=False, **kw)


@pytest.mark.parametrize("name, n, kw", [("isac", 2, {}),
                                         ("isac", 2, {"share_critic_params": True}),
                                         ("sac", 1, {}),
                                         ("ppo", 1, {"ppo_epochs": 1})])  # fmt: skip
def test_a_decentralised_critic_trains_the_same_without_mate_observations(name, n, kw):
    """A decentralised critic reads no team-mate's observation anyway, so a recipe that leaves
    them out of masac's critic (``recipe=scratch_v10``) runs isac, sac and ppo unchanged: the
    same networks, and the same losses on the same batch, bit for bit."""
    from uwmarl.rl.learner import validate_algorithm

    validate_algorithm(AlgorithmConfig(name=name, centralised_critic=False, critic_mate_obs=False,
                                       **kw))  # fmt: skip
    learners, losses = [], []
    for mate_obs in (True, False):
        env, td = _batch(n)  # a fresh env each time: PPO collects its own rollout
        torch.manual_seed(3)
        learner = _learner(name, n, env, centralised_critic=False, critic_mate_obs=mate_obs, **kw)
        learners.append(learner.state_dict()["loss"])
        if name == "ppo":
            with torch.no_grad():
                td = env.rollout(8, learner.actor, break_when_any_done=False)
            torch.manual_seed(4)
            learner.observe(td)
            assert learner.updates > 0
            losses.append(learner.state_dict()["loss"])
        else:
            batch = prepare_batch(td.reshape(-1).select(*STORED_KEYS), reward_scale=1e-3,
                                  team=False)  # fmt: skip
            torch.manual_seed(4)
            losses.append({k: v.detach() for k, v in learner.losses(batch).items()})
    for a, b in (learners, losses):
        assert a.keys() == b.keys()
        for k in a:
            assert torch.equal(a[k], b[k]), k


def test_a_shared_critic_of_one_auv_is_the_one_network_sac_has():
    env = _env(1)
    sizes = [sum(p.numel() for p in _learner("sac", 1, env, share_critic_params=s).qvalue
                 .parameters()) for s in (False, True)]  # fmt: skip
    assert sizes[0] == sizes[1]


def test_shared_critic_is_not_a_team_critic():
    with pytest.raises(ConfigError, match="share_critic_params.*team_critic"):
        _learner("masac", 2, _env(2), share_critic_params=True, team_critic=True)


@pytest.mark.parametrize("name, n", [*SAC_FAMILY, ("ppo", 1)])
def test_matmul_precision_is_scoped_to_the_update(name, n, monkeypatch):
    """``algorithm.matmul_precision``: the update runs under it, and the process's own setting
    is back when the update returns (acting and evaluation keep theirs)."""
    seen = []
    real = torch.nn.functional.linear

    def spy(*args, **kwargs):
        seen.append(torch.get_float32_matmul_precision())
        return real(*args, **kwargs)

    env, td = _batch(n)
    learner = _learner(name, n, env, matmul_precision="medium", **({"ppo_epochs": 1}
                                                                    if name == "ppo" else {}))
    before = torch.get_float32_matmul_precision()
    monkeypatch.setattr(torch.nn.functional, "linear", spy)
    if name == "ppo":
        with torch.no_grad():
            td = env.rollout(8, learner.actor, break_when_any_done=False)
        seen.clear()
        learner.observe(td)
    else:
        learner.buffer.extend(td.reshape(-1).select(*STORED_KEYS))
        learner.update()
    assert seen and set(seen) == {"medium"}
    assert torch.get_float32_matmul_precision() == before
