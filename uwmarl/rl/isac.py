"""ISAC: MASAC with decentralised critics Q_i(o_i, a_i) (independent SAC learners).

An ablation the paper lacks: the same actors, losses and budget as :mod:`uwmarl.rl.masac`, but each
AUV's critics see only its own observation and action, so the difference measures what
centralised training buys.
"""

from __future__ import annotations

from uwmarl.rl.masac import OffPolicyLearner, off_policy_kwargs
from uwmarl.rl.registry import register_algorithm


@register_algorithm("isac", doc="decentralised actors and decentralised critics")
def build_isac(params, *, obs_dim: int, action_spec, n_agents: int) -> OffPolicyLearner:
    return OffPolicyLearner(obs_dim=obs_dim, action_spec=action_spec, n_agents=n_agents,
                            centralised=False, **off_policy_kwargs(params))
