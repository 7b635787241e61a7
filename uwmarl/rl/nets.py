"""Network builders shared by every algorithm: actors, Q-critics and state-value critics.

All networks are :class:`torchrl.modules.MultiAgentMLP` over the agent dimension, so one code path
serves N = 1 (SAC, PPO) and N > 1 (MASAC, ISAC); widths come from the env's specs;
the TensorDict keys are :mod:`uwmarl.keys`.
"""

from __future__ import annotations

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal, ValueOperator

from uwmarl.keys import ACTION, LOC, LOG_PROB, OBS, Q_VALUE, SCALE, V_VALUE


def make_actor(
    *,
    obs_dim: int,
    action_spec,
    n_agents: int,
    share_params: bool,
    hidden: int,
    depth: int,
) -> ProbabilisticActor:
    """Decentralised stochastic actors pi_i(a_i | o_i) (eq 37): o_i -> TanhNormal on the box.

    ``action_spec`` is the unbatched leaf spec of ``("agents", "action")``, shape (N, A); its
    bounds become the TanhNormal's ``low`` / ``high``.
    """
    act_dim = action_spec.shape[-1]
    body = nn.Sequential(
        MultiAgentMLP(
            n_agent_inputs=obs_dim,
            n_agent_outputs=2 * act_dim,
            n_agents=n_agents,
            centralised=False,
            share_params=share_params,
            depth=depth,
            num_cells=hidden,
            activation_class=nn.ReLU,
        ),
        NormalParamExtractor(),  # (..., 2A) -> loc (..., A), positive scale (..., A)
    )
    params = [LOC, SCALE]
    module = TensorDictModule(body, in_keys=[OBS], out_keys=params)
    return ProbabilisticActor(
        module,
        spec=action_spec,
        in_keys=params,
        out_keys=[ACTION],
        distribution_class=TanhNormal,
        distribution_kwargs={"low": action_spec.space.low, "high": action_spec.space.high},
        return_log_prob=True,
        log_prob_key=LOG_PROB,
    )


class _ObsActionMLP(nn.Module):
    """Q network body: concatenates (o_i, a_i) per agent before a MultiAgentMLP."""

    def __init__(self, mlp: MultiAgentMLP) -> None:
        super().__init__()
        self.mlp = mlp

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.mlp(torch.cat([obs, action], -1))


def make_qvalue(
    *,
    obs_dim: int,
    act_dim: int,
    n_agents: int,
    centralised: bool,
    share_params: bool,
    hidden: int,
    depth: int,
) -> ValueOperator:
    """Soft Q-critic per AUV (eqs 38-39).

    ``centralised``: Q_i(x, a_1..a_N) with x = (o_1..o_N), every agent's input flattened (the
    MADDPG form of eqs 37-42); otherwise Q_i(o_i, a_i). ``share_params`` with ``centralised`` is a
    single team critic (all outputs equal). Output (..., N, 1).
    """
    mlp = MultiAgentMLP(
        n_agent_inputs=obs_dim + act_dim,
        n_agent_outputs=1,
        n_agents=n_agents,
        centralised=centralised,
        share_params=share_params,
        depth=depth,
        num_cells=hidden,
        activation_class=nn.ReLU,
    )
    return ValueOperator(_ObsActionMLP(mlp), in_keys=[OBS, ACTION], out_keys=[Q_VALUE])


def make_value(
    *,
    obs_dim: int,
    n_agents: int,
    centralised: bool,
    share_params: bool,
    hidden: int,
    depth: int,
) -> ValueOperator:
    """State-value critic V_i (PPO's baseline): (..., N, D_obs) -> (..., N, 1)."""
    mlp = MultiAgentMLP(
        n_agent_inputs=obs_dim,
        n_agent_outputs=1,
        n_agents=n_agents,
        centralised=centralised,
        share_params=share_params,
        depth=depth,
        num_cells=hidden,
        activation_class=nn.Tanh,
    )
    return ValueOperator(mlp, in_keys=[OBS], out_keys=[V_VALUE])
