"""PPO for one AUV (N = 1), the paper's on-policy baseline (Fig 6).

TorchRL's :class:`~torchrl.objectives.ClipPPOLoss` with :class:`~torchrl.objectives.value.GAE` on
the per-agent keys; the actor is the same TanhNormal actor as the SAC family
(:func:`uwmarl.rl.nets.make_actor`), the critic a state-value MLP. Each collector batch (B, T) gets
GAE advantages once, then ``ppo_epochs`` passes of shuffled minibatches of ``batch_size``.
Fields of ``AlgorithmConfig`` it reads: hidden, depth, lr, gamma, gae_lambda, clip_epsilon,
ppo_epochs, batch_size, entropy_coef, critic_coef, grad_clip, reward_scale, share_actor_params,
centralised_critic, actor_ema (the deployed policy a weight average of the actor, which
collects and trains unchanged).
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.objectives import ClipPPOLoss, ValueEstimators

from uwmarl.keys import ACTION, DONE, LOG_PROB, REWARD, TERMINATED, V_VALUE
from uwmarl.rl.learner import LearnerState, check_finite, deployed_policy, prepare_batch
from uwmarl.rl.nets import make_actor, make_value
from uwmarl.rl.registry import register_algorithm
from uwmarl.utils import ConfigError, matmul_precision
from uwmarl.utils.device import check_matmul_precision


class PPOLearner(LearnerState):
    """Clipped PPO with GAE. Arguments: see :class:`uwmarl.rl.config.AlgorithmConfig`."""

    def __init__(
        self,
        *,
        obs_dim: int,
        action_spec,
        n_agents: int,
        centralised: bool,
        share_actor_params: bool,
        hidden: int,
        depth: int,
        lr: float,
        gamma: float,
        gae_lambda: float,
        clip_epsilon: float,
        ppo_epochs: int,
        batch_size: int,
        entropy_coef: float,
        critic_coef: float,
        grad_clip: float | None,
        reward_scale: float,
        actor_ema: float | None = None,
        matmul_precision: str = "highest",
        device: torch.device | str = "cpu",
    ) -> None:
        self.matmul_precision = check_matmul_precision(matmul_precision)
        if ppo_epochs < 1:
            raise ConfigError(f"algorithm.ppo_epochs={ppo_epochs} must be >= 1")
        self.n_agents = n_agents
        # built on the CPU (the same initial weights on every device), then moved to ``device``
        self.device = device = torch.device(device)
        action_spec = action_spec.to(device)  # its bounds parametrise the actor's distribution
        self.actor = make_actor(obs_dim=obs_dim, action_spec=action_spec, n_agents=n_agents,
                                share_params=share_actor_params, hidden=hidden, depth=depth)
        self.critic = make_value(obs_dim=obs_dim, n_agents=n_agents, centralised=centralised,
                                 share_params=False, hidden=hidden, depth=depth)
        self.loss = ClipPPOLoss(self.actor, self.critic, clip_epsilon=clip_epsilon,
                                entropy_coeff=entropy_coef, critic_coeff=critic_coef,
                                normalize_advantage=True)  # fmt: skip
        self.loss.set_keys(reward=REWARD, action=ACTION, sample_log_prob=LOG_PROB, value=V_VALUE,
                           done=DONE, terminated=TERMINATED,
                           advantage=("agents", "advantage"),
                           value_target=("agents", "value_target"))  # fmt: skip
        self.loss.make_value_estimator(ValueEstimators.GAE, gamma=gamma, lmbda=gae_lambda)
        self.loss.to(device)
        # the deployed policy: the learned actor (which collects), or a Polyak average of it
        # (after the actor is on ``device``: the average is a copy)
        self.policy, self._average = deployed_policy(self.actor, actor_ema)
        self.optimisers = {"ppo": torch.optim.Adam(self.loss.parameters(), lr=lr)}
        self.ppo_epochs = ppo_epochs
        self.batch_size = batch_size
        self.grad_clip = grad_clip
        self.reward_scale = reward_scale
        self.frames = 0
        self.updates = 0

    def behaviour(self, td: TensorDictBase) -> TensorDictBase:
        """Collector policy: samples of pi with their log-probabilities (needed by the ratio)."""
        return self.actor(td)

    def losses(self, batch: TensorDictBase) -> dict[str, torch.Tensor]:
        out = self.loss(batch)
        return {k: out[k] for k in ("loss_objective", "loss_critic", "loss_entropy")}

    def observe(self, batch: TensorDictBase) -> dict[str, float]:
        """GAE on the batch (B, T), then ``ppo_epochs`` x minibatch updates; mean losses."""
        with matmul_precision(self.matmul_precision):
            return self._observe(batch)

    def _observe(self, batch: TensorDictBase) -> dict[str, float]:
        self.frames += batch.numel()
        batch = prepare_batch(batch, reward_scale=self.reward_scale, team=False)
        with torch.no_grad():
            self.loss.value_estimator(batch, params=self.loss.critic_network_params,
                                      target_params=self.loss.target_critic_network_params)
        flat = batch.reshape(-1)
        n = flat.shape[0]
        mb = min(self.batch_size, n)
        logs: dict[str, float] = {}
        count = 0
        opt = self.optimisers["ppo"]
        for _ in range(self.ppo_epochs):
            perm = torch.randperm(n).to(self.device)  # global CPU RNG: checkpointed
            for start in range(0, n - mb + 1, mb):
                out = self.losses(flat[perm[start:start + mb]])
                check_finite({f"loss/{k[5:]}": v for k, v in out.items()},
                             f"at update {self.updates + 1}")
                opt.zero_grad(set_to_none=True)
                (out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]).backward()
                if self.grad_clip is not None:
                    torch.nn.utils.clip_grad_norm_(self.loss.parameters(), self.grad_clip)
                opt.step()
                if self._average is not None:
                    self._average.step()
                self.updates += 1
                count += 1
                for k, v in out.items():
                    logs[f"loss/{k[5:]}"] = logs.get(f"loss/{k[5:]}", 0.0) + float(v.detach())
        return {k: v / count for k, v in logs.items()}


@register_algorithm("ppo", single_agent=True, off_policy=False, doc="clipped PPO with GAE, one AUV")
def build_ppo(params, *, obs_dim: int, action_spec, n_agents: int, device="cpu") -> PPOLearner:
    if params.compile:
        raise ConfigError("algorithm.compile=true compiles the SAC family's update (masac, isac, "
                          "sac), not ppo's")  # fmt: skip
    # algorithm.fast_update and algorithm.fused_critics are the SAC family's update: PPO (no twin
    # critics) trains the same with or without them, so a recipe that sets them runs PPO too
    return PPOLearner(
        obs_dim=obs_dim, action_spec=action_spec, n_agents=n_agents, device=device,
        centralised=params.centralised_critic, share_actor_params=params.share_actor_params,
        hidden=params.hidden, depth=params.depth, lr=params.lr, gamma=params.gamma,
        gae_lambda=params.gae_lambda, clip_epsilon=params.clip_epsilon,
        ppo_epochs=params.ppo_epochs, batch_size=params.batch_size,
        entropy_coef=params.entropy_coef, critic_coef=params.critic_coef,
        grad_clip=params.grad_clip, reward_scale=params.reward_scale,
        actor_ema=params.actor_ema, matmul_precision=params.matmul_precision,
    )  # fmt: skip
