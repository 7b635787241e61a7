"""The SAC-family learner shared by ``masac``, ``isac`` and ``sac`` (and PPO's batch helpers).

:class:`OffPolicyLearner` is TorchRL's stock :class:`~torchrl.objectives.SACLoss` (SAC v2, no V
network) with its keys pointed at the per-agent ``("agents", ...)`` entries, so every quantity
carries the agent dimension N (the MASAC equations are in :mod:`uwmarl.rl.algorithms.masac`):
actors from :func:`uwmarl.rl.nets.make_actor`, twin Q-critics (centralised or not) with
soft-updated targets, fixed or tuned alpha, Adam per parameter group, one backward of the summed
losses per update, and a uniform replay buffer. The algorithms differ only in the critic's inputs
and the agent count. Fields of ``AlgorithmConfig`` it reads: hidden, depth, lr, gamma, tau, alpha,
alpha_auto, target_entropy, buffer_size, batch_size, updates_per_frame, warmup_frames, grad_clip,
reward_scale, loss_function, n_step, fast_update, fused_critics, compile, actor_ema, team_critic,
share_actor_params, share_critic_params, actor_own_critic, critic_mate_obs.

Every learner offers the same surface to the training loop: ``behaviour(td)`` (collector policy),
``actor`` (the learned policy module), ``policy`` (the deployed one: ``actor``, or its weight
average with ``actor_ema``), ``observe(batch) -> logs``, ``frames``, ``updates``,
``state_dict()`` / ``load_state_dict()``, ``load_policy_state()`` (the networks only).
"""

from __future__ import annotations

import copy

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.objectives import SACLoss, SoftUpdate, ValueEstimators

from uwmarl.keys import ACTION, DONE, OBS, Q_VALUE, REWARD, TERMINATED
from uwmarl.rl.nets import make_actor, make_qvalue
from uwmarl.utils import ConfigError, TrainingDiverged, first_compiled_call, matmul_precision
from uwmarl.utils.device import check_matmul_precision

#: what the replay buffer keeps of each transition (the rest of the env's output is diagnostics)
STORED_KEYS = (OBS, ACTION, ("next", *OBS), ("next", *REWARD), ("next", *DONE),
               ("next", *TERMINATED))  # fmt: skip


#: the critic regression losses ``algorithm.loss_function`` names
LOSS_FUNCTIONS = ("l2", "smooth_l1")


def prepare_batch(batch: TensorDictBase, *, reward_scale: float, team: bool) -> TensorDictBase:
    """Learner's view of sampled transitions (batch (..., ), agents (..., N)).

    * rewards scaled by ``reward_scale`` (and averaged over the team for a team critic);
    * non-finite next observations of terminated transitions zeroed: their value is masked by
      (1 - terminated) in the TD target, but NaN * 0 is NaN, so they must not reach the critic.
    """
    batch = batch.clone(False)
    r = batch.get(("next", *REWARD)) * reward_scale
    if team:
        r = r.mean(-2, keepdim=True).expand_as(r)
    batch.set(("next", *REWARD), r)
    nxt = batch.get(("next", *OBS))
    term = batch.get(("next", *TERMINATED))  # (..., N, 1) broadcasts over D_obs
    batch.set(("next", *OBS), torch.where(term & ~torch.isfinite(nxt), 0.0, nxt))
    return batch


#: per-agent count of env steps the stored next observation lies ahead (n-step returns)
STEPS = ("agents", "steps_to_next_obs")


def n_step_batch(batch: TensorDictBase, *, n: int, gamma: float) -> TensorDictBase:
    """n-step transitions of a collector batch (B, T): for each t the discounted reward
    sum_{j<k} gamma^j r_{t+j}, the next observation / flags of step t+k-1 and ``STEPS`` = k, where
    k <= n stops after the first done (an episode boundary) and at the batch's end (T).

    TorchRL's TD0 estimator discounts the bootstrap by gamma^k when ``STEPS`` is present, so the
    target is the n-step one, y = R^(k) + gamma^k (1 - d) V(x_{t+k}). ``n = 1`` gives the
    one-step transitions with ``STEPS`` = 1 (the learner then stores the batch as it is).
    """
    r = batch.get(("next", *REWARD))  # (B, T, N, 1)
    done = batch.get(("next", *DONE))
    T = r.shape[1]
    ret = torch.zeros_like(r)
    steps = torch.zeros(r.shape, dtype=torch.long, device=r.device)
    alive = torch.ones_like(done)
    for j in range(min(n, T)):
        # step t + j for every t (beyond the batch's end: not valid)
        r_j = torch.nn.functional.pad(r[:, j:], (0, 0, 0, 0, 0, j))
        d_j = torch.nn.functional.pad(done[:, j:], (0, 0, 0, 0, 0, j), value=True)
        valid = alive & (torch.arange(T, device=r.device) + j < T).view(1, T, 1, 1)
        ret = ret + torch.where(valid, (gamma ** j) * r_j, 0.0)
        steps = steps + valid.long()
        alive = valid & ~d_j
    out = batch.select(*STORED_KEYS).clone(False)
    last = (torch.arange(T, device=r.device).view(1, T, 1, 1) + steps - 1)  # (B, T, N, 1)
    for key in (("next", *OBS), ("next", *DONE), ("next", *TERMINATED)):
        x = batch.get(key)
        idx = last.expand(*last.shape[:3], x.shape[-1])
        out.set(key, x.gather(1, idx))
    out.set(("next", *REWARD), ret)
    out.set(STEPS, steps.to(r.dtype))
    return out


def validate_algorithm(params) -> None:
    """The ``algorithm`` node's checks beyond its declared ranges (the CLI's precheck, before any
    work; the learners repeat them): a one-line ConfigError naming the key."""
    _check_loss_function(params.loss_function)
    check_matmul_precision(params.matmul_precision)
    _check_fused_critics(params.fused_critics, params.fast_update)
    _check_critic_mate_obs(params.critic_mate_obs, centralised=params.centralised_critic,
                           team=params.team_critic, shared=params.share_critic_params)


def _check_critic_mate_obs(mate_obs: bool, *, centralised: bool, team: bool,
                           shared: bool) -> None:
    """``critic_mate_obs=false`` is a form of the shared ego-ordered centralised critic. A
    decentralised critic (isac, sac, PPO's value) reads no team-mate's observation anyway, so
    there it trains the same (as ``actor_own_critic`` does); a per-AUV or team critic reading
    every observation has no such form."""
    ego = centralised and shared and not team
    if not mate_obs and (centralised or team) and not ego:
        raise ConfigError("algorithm.critic_mate_obs=false is a form of the shared centralised "
                          "critic: it needs algorithm.share_critic_params=true, "
                          "team_critic=false")


def _check_fused_critics(fused: bool, fast: bool) -> None:
    if fused and not fast:
        raise ConfigError("algorithm.fused_critics=true evaluates the stacked networks of the fast "
                          "update: it needs algorithm.fast_update=true")


class FusedTwinSACLoss(SACLoss):
    """TorchRL's :class:`~torchrl.objectives.SACLoss` whose twin critics are evaluated in one call
    of the stacked networks (``algorithm.fused_critics``): SACLoss keeps the twins' parameters
    stacked on a leading dimension and maps a functional call over it with ``vmap``; here those
    stacked parameters go to :meth:`uwmarl.rl.nets.StackedMLP.members_forward` as they are,
    which runs both twins as one batched product per layer on the critic's inputs expanded to
    the twins. Every other part of the loss (targets, alpha, the actor loss, the reductions) is
    SACLoss's own; the output is what the ``vmap`` gives, to float rounding. Of the input only
    the critic's in-keys are read and only its value is returned (what SACLoss reads of the
    map's output)."""

    def _make_vmap(self):
        super()._make_vmap()
        self._vmap_qnetworkN0 = self._twins_call  # the (None, 0) map: one input, stacked params
        body = self.qvalue_network.module  # nets._ObsActionMLP or nets._EgoJointMLP
        self._twin_keys = [(("module", "mlp", f"weight_{i}"), ("module", "mlp", f"bias_{i}"))
                           for i in range(body.mlp.n_layers)]  # fmt: skip

    def _twins_call(self, tensordict: TensorDictBase, params) -> TensorDictBase:
        e = params.batch_size[0]
        obs_key, act_key = self.qvalue_network.in_keys
        obs, act = tensordict.get(obs_key), tensordict.get(act_key)
        weights = [(params.get(w), params.get(b)) for w, b in self._twin_keys]
        q = self.qvalue_network.module.members(obs.expand(e, *obs.shape),
                                               act.expand(e, *act.shape), weights)  # fmt: skip
        return TensorDict({self.qvalue_network.out_keys[0]: q},
                          batch_size=(e, *tensordict.batch_size), device=tensordict.device)


def _check_loss_function(name: str) -> None:
    if name not in LOSS_FUNCTIONS:
        raise ConfigError(f"algorithm.loss_function={name!r}: use {' or '.join(LOSS_FUNCTIONS)}")


def check_finite(losses: dict[str, torch.Tensor], where: str) -> None:
    """Raise :class:`TrainingDiverged` naming the first non-finite loss."""
    for name, value in losses.items():
        if not bool(torch.isfinite(value).all()):
            raise TrainingDiverged(f"non-finite {name} ({float(value)}) {where}")


class PolicyAverage:
    """``algorithm.actor_ema``: a Polyak average of an actor's weights, ``w_avg <- w_avg +
    rate (w - w_avg)`` after each of the actor's updates (:meth:`step`); ``module`` is the
    deployed policy, a gradient-free copy of the actor, while the actor keeps collecting and
    training. One concept for every learner that averages (the SAC family and PPO)."""

    def __init__(self, actor: torch.nn.Module, rate: float) -> None:
        self.rate = rate
        self.module = copy.deepcopy(actor).requires_grad_(False)
        self._pairs = (list(self.module.parameters()), list(actor.parameters()))

    @torch.no_grad()
    def step(self) -> None:
        torch._foreach_lerp_(*self._pairs, self.rate)


def deployed_policy(actor: torch.nn.Module, rate: float | None):
    """(the deployed policy, its :class:`PolicyAverage` or ``None``): the actor itself unless
    ``rate`` (``algorithm.actor_ema``) is set."""
    if rate is None:
        return actor, None
    average = PolicyAverage(actor, rate)
    return average.module, average


class LearnerState:
    """What every learner's checkpoint holds in the same form: the networks (targets and
    log-alpha included, all in ``self.loss``), the deployed weight average when there is one
    (``self._average`` / ``self.policy``), the optimisers and the counters. A learner adds its
    own entries (the replay buffer) through ``_extra_state`` / ``_load_extra_state``."""

    def state_dict(self) -> dict:
        """Everything needed to continue exactly."""
        state = {
            "loss": self.loss.state_dict(),
            "optimisers": {k: o.state_dict() for k, o in self.optimisers.items()},
            **self._extra_state(),
        }
        if self._average is not None:
            state["policy"] = self.policy.state_dict()
        return state

    def load_policy_state(self, state: dict) -> None:
        """The deployed policy's weights from a ``state_dict`` (the networks, without the
        optimisers or a replay buffer): what evaluation needs of a checkpoint."""
        self.loss.load_state_dict(state["loss"])
        if self._average is not None:
            self.policy.load_state_dict(state["policy"])

    def load_state_dict(self, state: dict) -> None:
        self.load_policy_state(state)
        for k, o in self.optimisers.items():
            o.load_state_dict(state["optimisers"][k])
        self._load_extra_state(state)

    def _extra_state(self) -> dict:
        return {"counters": {"frames": self.frames, "updates": self.updates}}

    def _load_extra_state(self, state: dict) -> None:
        self.frames = state["counters"]["frames"]
        self.updates = state["counters"]["updates"]


class OffPolicyLearner(LearnerState):
    """SAC-family learner: actors, twin critics, targets, alpha, optimisers, replay buffer.

    Args:
        obs_dim: D_obs per agent. action_spec: unbatched ``("agents", "action")`` spec (N, 2).
        centralised: critics read every agent's (o, a) (MASAC) or only their own (ISAC).
        team_critic: one shared critic trained on the team-mean reward.
        device: where the networks, the loss module (targets, log-alpha), the optimiser states
            and the replay storage live; the networks are initialised on the CPU first, so every
            device starts from the same weights.
        Remaining arguments: see :class:`uwmarl.rl.config.AlgorithmConfig`.
    """

    def __init__(
        self,
        *,
        obs_dim: int,
        action_spec,
        n_agents: int,
        centralised: bool,
        team_critic: bool,
        share_actor_params: bool,
        share_critic_params: bool = False,
        actor_own_critic: bool = False,
        critic_mate_obs: bool = True,
        hidden: int,
        depth: int,
        lr: float,
        gamma: float,
        tau: float,
        alpha: float,
        alpha_auto: bool,
        target_entropy: float | None,
        buffer_size: int,
        batch_size: int,
        updates_per_frame: float,
        warmup_frames: int,
        grad_clip: float | None,
        reward_scale: float,
        loss_function: str,
        n_step: int = 1,
        fast_update: bool = False,
        fused_critics: bool = False,
        compile: bool = False,
        actor_ema: float | None = None,
        matmul_precision: str = "highest",
        device: torch.device | str = "cpu",
    ) -> None:
        self.matmul_precision = check_matmul_precision(matmul_precision)
        if batch_size > buffer_size:
            raise ConfigError(
                f"algorithm.batch_size={batch_size} is larger than "
                f"algorithm.buffer_size={buffer_size}"
            )
        _check_loss_function(loss_function)
        if share_critic_params and team_critic:
            raise ConfigError("algorithm.share_critic_params=true shares per-AUV critics: it "
                              "needs algorithm.team_critic=false (a team critic is one already)")
        _check_fused_critics(fused_critics, fast_update)
        if n_step < 1:
            raise ConfigError(f"algorithm.n_step={n_step} must be >= 1")
        if updates_per_frame < 0:
            raise ConfigError(f"algorithm.updates_per_frame={updates_per_frame} must be >= 0")
        ego = share_critic_params and centralised
        if actor_own_critic and (centralised or team_critic) and not ego:
            raise ConfigError("algorithm.actor_own_critic=true needs the shared centralised "
                              "critic: algorithm.share_critic_params=true, team_critic=false")
        _check_critic_mate_obs(critic_mate_obs, centralised=centralised, team=team_critic,
                               shared=share_critic_params)
        self.n_agents = n_agents
        self.device = device = torch.device(device)
        # the action bounds parametrise the actor's distribution: on the device from the start
        self.action_spec = action_spec = action_spec.to(device)
        self.actor = make_actor(obs_dim=obs_dim, action_spec=action_spec, n_agents=n_agents,
                                share_params=share_actor_params, hidden=hidden, depth=depth,
                                stacked=fast_update)  # fmt: skip
        # share_critic_params: the ego-ordered joint critic (centralised), or one Q(o_i, a_i)
        # network for every AUV (decentralised: isac, sac)
        self.qvalue = make_qvalue(obs_dim=obs_dim, act_dim=action_spec.shape[-1],
                                  n_agents=n_agents, centralised=centralised or team_critic,
                                  share_params=team_critic or (share_critic_params
                                                               and not centralised),
                                  hidden=hidden, depth=depth, stacked=fast_update,
                                  ego=ego, own_action_grad=actor_own_critic and ego,
                                  mate_obs=critic_mate_obs or not ego)  # fmt: skip
        # target entropy per AUV: log pi_i is per agent (..., N), so -A, not -N A as "auto" gives
        tgt_ent = -float(action_spec.shape[-1]) if target_entropy is None else target_entropy
        self.loss = (FusedTwinSACLoss if fused_critics else SACLoss)(
            actor_network=self.actor,
            qvalue_network=self.qvalue,
            num_qvalue_nets=2,
            loss_function=loss_function,
            alpha_init=alpha,
            fixed_alpha=not alpha_auto,
            target_entropy=tgt_ent,
            delay_qvalue=True,
            action_spec=action_spec,
        )
        self.loss.set_keys(state_action_value=Q_VALUE, action=ACTION, reward=REWARD, done=DONE,
                           terminated=TERMINATED)  # fmt: skip
        self.loss.make_value_estimator(ValueEstimators.TD0, gamma=gamma)
        self.loss.value_estimator.set_keys(steps_to_next_obs=STEPS)
        self.n_step, self.gamma = n_step, gamma
        self.loss.to(device)  # networks, targets, log-alpha (shared with self.actor)
        self.target_updater = SoftUpdate(self.loss, tau=tau)
        # the fast update: one fused kernel per Adam step (the same update rule)
        adam = {"fused": True} if fast_update else {}
        self.optimisers = {
            "actor": torch.optim.Adam(self.loss.actor_network_params.values(True, True), lr=lr,
                                      **adam),
            "qvalue": torch.optim.Adam(self.loss.qvalue_network_params.values(True, True), lr=lr,
                                       **adam),
        }
        if alpha_auto:
            self.optimisers["alpha"] = torch.optim.Adam([self.loss.log_alpha], lr=lr, **adam)
        self.fast_update = fast_update
        # algorithm.compile: the forward pass of the update compiled once (static shapes)
        self._forward = torch.compile(self._prepared_losses, dynamic=False) if compile else None
        self._compiled_once = False
        # the deployed policy: the learned actor, or a Polyak average of its weights
        self.policy, self._average = deployed_policy(self.actor, actor_ema)
        self.buffer = TensorDictReplayBuffer(
            storage=LazyTensorStorage(buffer_size, device=device), batch_size=batch_size
        )
        self.batch_size = batch_size
        self.updates_per_frame = updates_per_frame
        self.warmup_frames = warmup_frames
        self.grad_clip = grad_clip
        self.reward_scale = reward_scale
        self.team = team_critic
        self.frames = 0
        self.updates = 0
        self._credit = 0.0  # fractional updates carried over between batches

    # ------------------------------------------------------------------ acting

    #: optional warm-up behaviour ``(td) -> td`` (e.g. a noisy scripted tracker); ``None``: uniform
    warmup_policy = None

    def behaviour(self, td: TensorDictBase) -> TensorDictBase:
        """Collector policy: the warm-up behaviour (uniform random actions unless
        ``warmup_policy`` is set) for the first ``warmup_frames`` frames, then samples of pi."""
        if self.frames < self.warmup_frames:
            if self.warmup_policy is not None:
                return self.warmup_policy(td)
            shape = (*td.batch_size, self.n_agents, self.action_spec.shape[-1])
            # global RNG (the CUDA one on a CUDA device): checkpointed
            td.set(ACTION, torch.rand(shape, device=self.device) * 2.0 - 1.0)
            return td
        return self.actor(td)

    # ------------------------------------------------------------------ learning

    def losses(self, batch: TensorDictBase) -> dict[str, torch.Tensor]:
        """SACLoss terms on a prepared batch: ``loss_actor``, ``loss_qvalue``, ``loss_alpha``."""
        out = self.loss(batch)
        return {k: out[k] for k in ("loss_actor", "loss_qvalue", "loss_alpha", "alpha", "entropy")}

    def sample(self) -> TensorDictBase:
        """A uniform sample of ``batch_size`` stored transitions. The fast update indexes the
        storage directly: the same ``torch.randint`` draw as the buffer's sampler (so the same
        rows), without the buffer's per-call machinery."""
        if not self.fast_update:
            return self.buffer.sample()
        storage = self.buffer.storage
        idx = torch.randint(0, len(storage), (self.batch_size,), device=self.device)
        return storage.get(idx)

    def _prepared_losses(self, batch: TensorDictBase) -> dict[str, torch.Tensor]:
        """The losses of a sampled batch: the part of the update ``algorithm.compile`` compiles."""
        return self.losses(prepare_batch(batch, reward_scale=self.reward_scale, team=self.team))

    def _forward_pass(self, batch: TensorDictBase) -> dict[str, torch.Tensor]:
        if self._forward is None:
            return self._prepared_losses(batch)
        if self._compiled_once:
            return self._forward(batch)
        out = first_compiled_call(self._forward, "algorithm.compile", batch)
        self._compiled_once = True
        return out

    def update(self) -> dict[str, float]:
        """One gradient step of actors, critics (and alpha) on a uniform sample; soft update."""
        with matmul_precision(self.matmul_precision):
            out = self._forward_pass(self.sample())
            check_finite({f"loss/{k[5:]}": out[k] for k in ("loss_actor", "loss_qvalue",
                                                            "loss_alpha")},
                         f"at update {self.updates + 1}")
            for opt in self.optimisers.values():
                opt.zero_grad(set_to_none=True)
            # each term only reaches its own parameters (SACLoss detaches the rest), so one
            # backward of the sum gives every optimiser its own gradient
            (out["loss_actor"] + out["loss_qvalue"] + out["loss_alpha"]).backward()
        if self.grad_clip is not None:
            for opt in self.optimisers.values():
                torch.nn.utils.clip_grad_norm_(opt.param_groups[0]["params"], self.grad_clip,
                                               foreach=self.fast_update or None)
        for opt in self.optimisers.values():
            opt.step()
        self.target_updater.step()
        if self._average is not None:
            self._average.step()
        self.updates += 1
        names = {"loss_actor": "loss/actor", "loss_qvalue": "loss/qvalue",
                 "loss_alpha": "loss/alpha", "alpha": "loss/alpha_value", "entropy": "loss/entropy"}
        return {name: float(out[k].detach()) for k, name in names.items()}

    def observe(self, batch: TensorDictBase) -> dict[str, float]:
        """Store a collector batch (B, T) and run ``updates_per_frame`` updates per frame.

        Returns the mean of each logged loss over this batch's updates (empty if none ran).
        """
        if self.n_step > 1:
            batch = n_step_batch(batch, n=self.n_step, gamma=self.gamma)
        self.buffer.extend(batch.select(*STORED_KEYS, STEPS, strict=False).reshape(-1))
        n_frames = batch.numel()
        self.frames += n_frames
        if self.frames < self.warmup_frames or len(self.buffer) < self.batch_size:
            return {}
        self._credit += n_frames * self.updates_per_frame
        n_updates = int(self._credit)
        self._credit -= n_updates
        logs: dict[str, float] = {}
        for _ in range(n_updates):
            for k, v in self.update().items():
                logs[k] = logs.get(k, 0.0) + v / n_updates
        return logs

    # ------------------------------------------------------------------ state

    def _extra_state(self) -> dict:
        """The replay buffer and the update credit, besides :class:`LearnerState`'s entries."""
        return {"buffer": buffer_state(self.buffer),
                "counters": {"frames": self.frames, "updates": self.updates,
                             "credit": self._credit}}  # fmt: skip

    def _load_extra_state(self, state: dict) -> None:
        load_buffer_state(self.buffer, state["buffer"])
        c = state["counters"]
        self.frames, self.updates, self._credit = c["frames"], c["updates"], c["credit"]


def buffer_state(buffer: TensorDictReplayBuffer) -> dict:
    """The filled rows of a uniform replay buffer and its write cursor: what exact resume needs,
    without the unwritten (uninitialised) part of the storage, so identical runs give identical
    checkpoint bytes."""
    n = len(buffer.storage)
    return {"rows": buffer.storage._storage[:n].clone() if n else None, "len": n,
            "writer": buffer._writer.state_dict()}  # fmt: skip


def load_buffer_state(buffer: TensorDictReplayBuffer, state: dict) -> None:
    """Inverse of :func:`buffer_state` on a fresh buffer of the same capacity (rows keep their
    storage indices, so sampling continues exactly)."""
    if "rows" not in state:  # checkpoints written before: the storage's own state
        buffer.load_state_dict(state)
        return
    if state["len"]:
        rows = state["rows"].to(buffer.storage.device)
        buffer.storage.set(torch.arange(state["len"]), rows)
    buffer._writer.load_state_dict(state["writer"])


def off_policy_kwargs(params) -> dict:
    """The ``AlgorithmConfig`` fields :class:`OffPolicyLearner` takes, as keyword arguments."""
    return {
        "team_critic": params.team_critic,
        "share_actor_params": params.share_actor_params,
        "share_critic_params": params.share_critic_params,
        "actor_own_critic": params.actor_own_critic,
        "critic_mate_obs": params.critic_mate_obs,
        "hidden": params.hidden,
        "depth": params.depth,
        "lr": params.lr,
        "gamma": params.gamma,
        "tau": params.tau,
        "alpha": params.alpha,
        "alpha_auto": params.alpha_auto,
        "target_entropy": params.target_entropy,
        "buffer_size": params.buffer_size,
        "batch_size": params.batch_size,
        "updates_per_frame": params.updates_per_frame,
        "warmup_frames": params.warmup_frames,
        "grad_clip": params.grad_clip,
        "reward_scale": params.reward_scale,
        "loss_function": params.loss_function,
        "n_step": params.n_step,
        "fast_update": params.fast_update,
        "fused_critics": params.fused_critics,
        "compile": params.compile,
        "actor_ema": params.actor_ema,
        "matmul_precision": params.matmul_precision,
    }
