"""MASAC (Sec IV-B, eqs 36-42): decentralised actors, centralised twin soft Q-critics per AUV.

The learner is :class:`uwmarl.rl.learner.OffPolicyLearner` (TorchRL's ``SACLoss`` on the per-agent
keys) with centralised critics:

* actors pi_i(a_i | o_i): :func:`uwmarl.rl.nets.make_actor` (eq 37);
* twin critics Q_{1i}, Q_{2i}(x, a_1..a_N), x = (o_1..o_N), with soft-updated targets
  (eqs 38-41: y_i = r_i + gamma (1 - d) [min_j Q^-_{ji}(x', a') - alpha log pi_i(a'_i | o'_i)]);
* actor loss E[alpha log pi_i(a_i | o_i) - min_j Q_{ji}(x, a_1..a_N)] (eq 42), where the other
  agents' actions are the current policies' samples (SACLoss samples all agents jointly). The
  loss is averaged over agents, so with centralised critics actor i also follows its team-mates'
  critics through a_i (a cooperative coupling; MADDPG would use Q_i alone with buffer actions);
* alpha fixed at Table I's 0.2, or tuned (``alpha_auto``) to a per-AUV target entropy.

``isac`` (decentralised critics Q_i(o_i, a_i), an ablation the paper lacks: what centralised
training buys) and ``sac`` (one AUV, the paper's single-agent baseline, where both critics
coincide) are the same learner and are registered here too.
"""

from __future__ import annotations

from uwmarl.rl.learner import OffPolicyLearner, off_policy_kwargs
from uwmarl.rl.registry import register_algorithm


@register_algorithm("masac", doc="decentralised actors, centralised twin critics (eqs 36-42)")
def build_masac(params, *, obs_dim: int, action_spec, n_agents: int,
                device="cpu") -> OffPolicyLearner:
    return OffPolicyLearner(obs_dim=obs_dim, action_spec=action_spec, n_agents=n_agents,
                            centralised=params.centralised_critic, device=device,
                            **off_policy_kwargs(params))


@register_algorithm("isac", doc="decentralised actors and decentralised critics")
def build_isac(params, *, obs_dim: int, action_spec, n_agents: int,
               device="cpu") -> OffPolicyLearner:
    return OffPolicyLearner(obs_dim=obs_dim, action_spec=action_spec, n_agents=n_agents,
                            centralised=False, device=device, **off_policy_kwargs(params))


@register_algorithm("sac", single_agent=True, doc="soft actor-critic, one AUV")
def build_sac(params, *, obs_dim: int, action_spec, n_agents: int,
              device="cpu") -> OffPolicyLearner:
    return OffPolicyLearner(obs_dim=obs_dim, action_spec=action_spec, n_agents=n_agents,
                            centralised=False, device=device, **off_policy_kwargs(params))
