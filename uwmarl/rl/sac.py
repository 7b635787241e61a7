"""SAC for one AUV (N = 1), the paper's single-agent baseline (Fig 6).

The same learner as :mod:`uwmarl.rl.masac` with one agent, where centralised and decentralised
critics coincide: Q(o, a), twin critics with targets, fixed alpha 0.2 by default.
"""

from __future__ import annotations

from uwmarl.rl.masac import OffPolicyLearner, off_policy_kwargs
from uwmarl.rl.registry import register_algorithm


@register_algorithm("sac", single_agent=True, doc="soft actor-critic, one AUV")
def build_sac(params, *, obs_dim: int, action_spec, n_agents: int) -> OffPolicyLearner:
    return OffPolicyLearner(obs_dim=obs_dim, action_spec=action_spec, n_agents=n_agents,
                            centralised=False, **off_policy_kwargs(params))
