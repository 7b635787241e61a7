"""Network builders shared by every algorithm: actors, Q-critics and state-value critics.

All networks are :class:`torchrl.modules.MultiAgentMLP` over the agent dimension, so one code path
serves N = 1 (SAC, PPO) and N > 1 (MASAC, ISAC); widths come from the env's specs;
the TensorDict keys are :mod:`uwmarl.keys`. ``stacked=True`` builds the same networks as
:class:`StackedMLP` (the SAC family's ``algorithm.fast_update``), wrapped in modules that write
their outputs directly (:class:`_DirectWrite`).
"""

from __future__ import annotations

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal, ValueOperator

from uwmarl.keys import ACTION, LOC, LOG_PROB, OBS, Q_VALUE, SCALE, V_VALUE


class StackedMLP(nn.Module):
    """The network of a :class:`~torchrl.modules.MultiAgentMLP`, with its per-agent weights held
    as stacked tensors and applied by batched matrix products (``baddbmm``) instead of a
    ``vmap`` of functional calls over the agents: the same maths with less per-call overhead.

    It is built from a freshly initialised ``MultiAgentMLP`` with the same arguments (the same
    random draws, so the same initial weights), keeps its weight layout (P, out, in) and its
    parameter order (weight, bias per layer; SACLoss re-draws its second critic from them in that
    order), P = 1 with ``share_params``, N otherwise. ``forward`` takes (..., N, F) (several
    inputs are concatenated on the last dimension, as MultiAgentMLP does) and returns
    (..., N, n_agent_outputs); ``centralised`` flattens every agent's input for each agent.
    """

    def __init__(self, *, n_agent_inputs: int, n_agent_outputs: int, n_agents: int,
                 centralised: bool, share_params: bool, depth: int, num_cells: int,
                 activation_class: type[nn.Module]) -> None:
        super().__init__()
        ref = MultiAgentMLP(n_agent_inputs=n_agent_inputs, n_agent_outputs=n_agent_outputs,
                            n_agents=n_agents, centralised=centralised,
                            share_params=share_params, depth=depth, num_cells=num_cells,
                            activation_class=activation_class)  # fmt: skip
        self.n_agents, self.centralised, self.n_layers = n_agents, centralised, depth + 1
        self.activation = activation_class()
        for i in range(self.n_layers):  # MLP layers sit at Sequential indices 0, 2, 4, ...
            w = ref.params.get((str(2 * i), "weight")).detach()
            b = ref.params.get((str(2 * i), "bias")).detach()
            if w.ndim == 2:  # shared parameters: one network
                w, b = w.unsqueeze(0), b.unsqueeze(0)
            self.register_parameter(f"weight_{i}", nn.Parameter(w.clone()))
            self.register_parameter(f"bias_{i}", nn.Parameter(b.clone()))

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        x = torch.cat(inputs, -1) if len(inputs) > 1 else inputs[0]
        batch, n = x.shape[:-2], self.n_agents
        if self.centralised:  # every network reads the joint input
            h = x.reshape(1, -1, n * x.shape[-1])
        else:  # network i reads agent i's input: (N, M, F)
            h = x.reshape(-1, n, x.shape[-1]).transpose(0, 1)
        p = self.weight_0.shape[-3]
        if h.shape[0] < p:  # one joint input for N networks
            h = h.expand(p, -1, -1)
        for i in range(self.n_layers):
            w, b = getattr(self, f"weight_{i}"), getattr(self, f"bias_{i}")
            if h.shape[0] == p:
                h = torch.baddbmm(b.unsqueeze(-2), h, w.mT)
            else:  # one shared network over the N agents' inputs (broadcast)
                h = torch.matmul(h, w.mT) + b.unsqueeze(-2)
            if i < self.n_layers - 1:
                h = self.activation(h)
        if h.shape[0] != n:  # one shared network: every agent gets its output
            h = h.expand(n, -1, -1)
        return h.transpose(0, 1).reshape(*batch, n, h.shape[-1])

    def members_forward(self, x: torch.Tensor, params) -> torch.Tensor:
        """E members of an ensemble of this network in one call: ``params`` holds the members'
        ``[(weight_i, bias_i), ...]`` with a leading member dimension E (weight_i (E, P, out,
        in)), as SACLoss stacks its twin critics, and the input (E, ..., N, F) holds member e's
        input at index e. Returns (E, ..., N, n_agent_outputs): member e's output at index e,
        what E separate calls (or a ``vmap`` over the members) compute, to float rounding. Each
        layer is one ``baddbmm`` over the E x P networks; a shared network (P = 1) reads its N
        agents' inputs as N x M rows of one product."""
        e, batch, n = x.shape[0], x.shape[1:-2], self.n_agents
        p = params[0][0].shape[-3]
        if self.centralised:  # every network reads the joint input: (E, 1, M, N F)
            h = x.reshape(e, 1, -1, n * x.shape[-1])
            if p > 1:
                h = h.expand(e, p, -1, -1)
        elif p == 1:  # one shared network over the N agents' inputs: (E, 1, M N, F)
            h = x.reshape(e, 1, -1, x.shape[-1])
        else:  # network i reads agent i's input: (E, N, M, F)
            h = x.reshape(e, -1, n, x.shape[-1]).transpose(1, 2)
        rows = h.shape[-2]
        h = h.reshape(e * p, rows, h.shape[-1])
        for i, (w, b) in enumerate(params):
            h = torch.baddbmm(b.reshape(e * p, 1, -1), h,
                              w.mT.reshape(e * p, w.shape[-1], w.shape[-2]))
            if i < self.n_layers - 1:
                h = self.activation(h)
        out = h.shape[-1]
        if self.centralised:  # (E, P, M, out): network i's output is agent i's
            h = h.reshape(e, p, -1, out).expand(e, n, -1, out).transpose(1, 2)
        elif p == 1:  # (E, M N, out): row order is (batch, agent)
            return h.reshape(e, *batch, n, out)
        else:
            h = h.reshape(e, n, -1, out).transpose(1, 2)
        return h.reshape(e, *batch, n, out)


class _DirectWrite:
    """Mixin for a :class:`~tensordict.nn.TensorDictModule` that writes its tensor outputs into
    the input TensorDict directly. The library's writer passes every output through
    ``TensorDict.from_any``, which returns a tensor unchanged but first asks the import system
    whether pandas is installed (a file-system search each call, 7 per SAC update); the result is
    the same TensorDict. Anything but in-place tensor outputs goes through the library's writer."""

    def _write_to_tensordict(self, tensordict, tensors, tensordict_out=None, out_keys=None):
        keys = self.out_keys_source if out_keys is None else out_keys
        if (tensordict_out is not None or self.inplace is not True or len(keys) != len(tensors)
                or not all(isinstance(t, torch.Tensor) for t in tensors)):
            return super()._write_to_tensordict(tensordict, tensors, tensordict_out, out_keys)
        for key, tensor in zip(keys, tensors):
            if key != "_":
                tensordict.set(key, tensor)
        return tensordict


class DirectTensorDictModule(_DirectWrite, TensorDictModule):
    """A TensorDictModule writing its outputs directly (:class:`_DirectWrite`)."""


class DirectValueOperator(_DirectWrite, ValueOperator):
    """A ValueOperator writing its outputs directly (:class:`_DirectWrite`)."""


def agent_mlp(stacked: bool, **kwargs) -> nn.Module:
    """A per-agent MLP: TorchRL's :class:`MultiAgentMLP`, or its :class:`StackedMLP` form."""
    return (StackedMLP if stacked else MultiAgentMLP)(**kwargs)


def value_operator(stacked: bool) -> type[ValueOperator]:
    """The value wrapper of the stacked (fast) networks writes directly; the other is TorchRL's."""
    return DirectValueOperator if stacked else ValueOperator


def make_actor(
    *,
    obs_dim: int,
    action_spec,
    n_agents: int,
    share_params: bool,
    hidden: int,
    depth: int,
    stacked: bool = False,
) -> ProbabilisticActor:
    """Decentralised stochastic actors pi_i(a_i | o_i) (eq 37): o_i -> TanhNormal on the box.

    ``action_spec`` is the unbatched leaf spec of ``("agents", "action")``, shape (N, A); its
    bounds become the TanhNormal's ``low`` / ``high``.
    """
    act_dim = action_spec.shape[-1]
    body = nn.Sequential(
        agent_mlp(
            stacked,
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
    module = (DirectTensorDictModule if stacked else TensorDictModule)(body, in_keys=[OBS],
                                                                       out_keys=params)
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
    """Q network body: concatenates (o_i, a_i) per agent before the per-agent MLP."""

    def __init__(self, mlp: nn.Module) -> None:
        super().__init__()
        self.mlp = mlp

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.mlp(torch.cat([obs, action], -1))

    def members(self, obs: torch.Tensor, action: torch.Tensor, params) -> torch.Tensor:
        """E members' values in one call (:meth:`StackedMLP.members_forward`): inputs
        (E, ..., N, F), ``params`` the members' stacked ``[(weight_i, bias_i), ...]``."""
        return self.mlp.members_forward(torch.cat([obs, action], -1), params)


def ego_order(n_agents: int) -> torch.Tensor:
    """(N, N) agent indices: row i = i first, then the others in index order."""
    return torch.tensor([[i, *(j for j in range(n_agents) if j != i)]
                         for i in range(n_agents)])  # fmt: skip


class _EgoJointMLP(nn.Module):
    """Q network body of the shared centralised critic: AUV i's input is every AUV's (o, a) in
    AUV i's own order (its own pair first, then its team-mates'), fed to one network shared by
    the AUVs: Q_i(x, a) = Q(o_i, a_i, o_-i, a_-i). ``mate_obs=False``: the team-mates'
    observations are left out, Q_i = Q(o_i, a_i, a_-i) (every AUV's action, in AUV i's order).

    ``own_action_grad``: in row i the team-mates' pairs are constants (detached), so a gradient
    of Q_i reaches only a_i: an actor loss summed over the AUVs then trains actor i on Q_i alone
    (eq 42). The values are unchanged, and the critic's own gradients too (they never flow
    through the inputs)."""

    def __init__(self, mlp: nn.Module, n_agents: int, own_action_grad: bool = False,
                 mate_obs: bool = True) -> None:
        super().__init__()
        self.mlp = mlp
        self.own_action_grad, self.mate_obs = own_action_grad, mate_obs
        self.register_buffer("order", ego_order(n_agents), persistent=False)

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.mlp(self._joint(obs, action))

    def members(self, obs: torch.Tensor, action: torch.Tensor, params) -> torch.Tensor:
        """E members' values in one call (see :meth:`_ObsActionMLP.members`)."""
        return self.mlp.members_forward(self._joint(obs, action), params)

    def _joint(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """(..., N, F_in): row i is AUV i's critic input."""
        if not self.mate_obs:  # (o_i, a_i, a_-i): the actions in AUV i's order
            return torch.cat([obs, self._ego_rows(action).flatten(-2)], -1)
        return self._ego_rows(torch.cat([obs, action], -1)).flatten(-2)

    def _ego_rows(self, x: torch.Tensor) -> torch.Tensor:
        """(..., N, F) -> (..., N, N, F): row i holds the AUVs' entries in AUV i's order, the
        team-mates' ones constants with ``own_action_grad``."""
        rows = x[..., self.order, :]
        if self.own_action_grad:
            rows = torch.cat([rows[..., :1, :], rows[..., 1:, :].detach()], -2)
        return rows


def make_qvalue(
    *,
    obs_dim: int,
    act_dim: int,
    n_agents: int,
    centralised: bool,
    share_params: bool,
    hidden: int,
    depth: int,
    stacked: bool = False,
    ego: bool = False,
    own_action_grad: bool = False,
    mate_obs: bool = True,
) -> ValueOperator:
    """Soft Q-critic per AUV (eqs 38-39).

    ``centralised``: Q_i(x, a_1..a_N) with x = (o_1..o_N), every agent's input flattened (the
    MADDPG form of eqs 37-42); otherwise Q_i(o_i, a_i). ``share_params`` with ``centralised`` is a
    single team critic (all outputs equal); without it, one Q(o_i, a_i) network for every
    agent. ``ego`` (with ``centralised``): one network shared by the AUVs, AUV i reading the joint
    input in its own order (:class:`_EgoJointMLP`), so the outputs differ per AUV;
    ``own_action_grad`` (with ``ego``): Q_i's gradient reaches a_i only; ``mate_obs=False``
    (with ``ego``): Q_i(o_i, a_i, a_-i), no team-mate observation. Output (..., N, 1).
    """
    if own_action_grad and not ego:
        raise ValueError("own_action_grad needs the ego-ordered critic")
    if not mate_obs and not ego:
        raise ValueError("mate_obs=False is a form of the ego-ordered critic")
    if ego:
        if not centralised or share_params:
            raise ValueError("an ego-ordered critic is centralised and not a team critic")
        width = n_agents * (obs_dim + act_dim) if mate_obs else obs_dim + n_agents * act_dim
        mlp = agent_mlp(stacked, n_agent_inputs=width,
                        n_agent_outputs=1, n_agents=n_agents, centralised=False,
                        share_params=True, depth=depth, num_cells=hidden,
                        activation_class=nn.ReLU)  # fmt: skip
        return value_operator(stacked)(_EgoJointMLP(mlp, n_agents, own_action_grad, mate_obs),
                                       in_keys=[OBS, ACTION], out_keys=[Q_VALUE])  # fmt: skip
    mlp = agent_mlp(
        stacked,
        n_agent_inputs=obs_dim + act_dim,
        n_agent_outputs=1,
        n_agents=n_agents,
        centralised=centralised,
        share_params=share_params,
        depth=depth,
        num_cells=hidden,
        activation_class=nn.ReLU,
    )
    return value_operator(stacked)(_ObsActionMLP(mlp), in_keys=[OBS, ACTION], out_keys=[Q_VALUE])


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
