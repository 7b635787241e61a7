"""Typed schemas of the ``algorithm``, ``train`` and ``eval`` config groups.

The defaults are the values of the default run (MASAC, ``conf/algorithm/masac.yaml`` is empty):
Table I where the paper gives a value (lr 3e-4, gamma 0.99, soft update 0.01, alpha 0.2, replay
buffer 5e4, batch 256, hidden 256, 100 epochs); everything else is documented at its field.
``conf/algorithm/<name>.yaml`` (one file per registered algorithm, the file name is the registry
key), ``conf/train/*.yaml`` and ``conf/eval/*.yaml`` state only their deltas from them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from uwmarl.config import register


@dataclass
class AlgorithmConfig:
    """One learner. Off-policy (SAC family) and on-policy (PPO) fields share one schema; each
    algorithm reads the fields it needs (listed in its module docstring)."""

    name: str = "masac"
    """Registry key (``masac``, ``isac``, ``sac``, ``ppo``); must match the YAML file name."""
    n_agents: int | None = None
    """AUVs the algorithm trains; replaces ``env.n_agents`` (``None``: keep the env's).
    ``sac`` and ``ppo`` are single-AUV (N = 1)."""
    centralised_critic: bool = True
    """Critics see every AUV's observation and action, Q_i(x, a_1..a_N) (eqs 37-42); false gives
    decentralised critics Q_i(o_i, a_i) (the ``isac`` ablation)."""
    team_critic: bool = False
    """One shared critic for the team (trained on the team-mean reward) instead of one per AUV."""
    share_critic_params: bool = False
    """Centralised critics: one network shared by the AUVs, AUV i reading every AUV's (o, a) in
    its own order (its own pair first), Q_i = Q(o_i, a_i, o_-i, a_-i), each trained on its own
    reward; the AUVs are alike, so each AUV's transitions train the one critic (BenchMARL shares
    critic parameters by default). Decentralised critics (``isac``, ``sac``): one Q(o_i, a_i)
    network shared by the AUVs, so a recipe that shares critics applies to every SAC-family
    algorithm. Not with ``team_critic``. False: one critic network per AUV (eqs 37-42 as
    written)."""
    actor_own_critic: bool = False
    """Centralised critics (shared, ``share_critic_params``): actor i is trained on its own
    critic Q_i alone (eq 42 as written): its team-mates' sampled actions enter Q_i as constants,
    so no team-mate's critic pulls on a_i. False: SACLoss averages the actor loss over the AUVs
    with every action differentiable, so a_i also follows each team-mate's Q_j(x, a) (a
    cooperative coupling eq 42 does not have). Decentralised critics (``isac``, ``sac``) route
    this way by construction (a no-op there); not with per-AUV unshared centralised critics or a
    team critic."""
    critic_mate_obs: bool = True
    """The shared centralised critic (``share_critic_params``): AUV i's critic reads its
    team-mates' observations too, Q_i(o_i, a_i, o_-i, a_-i). False: only its own observation
    and every AUV's action, Q_i(o_i, a_i, a_-i) (centralised in the actions; the team-mates'
    positions and velocities relative to AUV i are in o_i already), an input of D_obs + N A
    instead of N (D_obs + A). A decentralised critic (isac, sac, PPO's value) reads no
    team-mate's observation anyway and trains the same; not with masac's per-AUV or team
    critics."""
    share_actor_params: bool = False
    """All AUVs use one actor network (parameter sharing); false: one actor per AUV."""
    hidden: int = 256
    """Hidden layer width of actors and critics (Table I)."""
    depth: int = 2
    """Hidden layers of actors and critics."""
    lr: float = 3.0e-4
    """Adam learning rate of actors, critics and alpha (Table I)."""
    gamma: float = 0.99
    """Discount factor (Table I)."""
    tau: float = 0.01
    """Soft-update rate of the target critics, eta in Table I."""
    alpha: float = 0.2
    """Entropy coefficient alpha (Table I); the initial value when ``alpha_auto``."""
    alpha_auto: bool = False
    """Tune alpha towards ``target_entropy`` (SAC v2) instead of keeping it fixed."""
    target_entropy: float | None = None
    """Target entropy per AUV in nats; ``None``: -(action dimensions) = -2."""
    buffer_size: int = 50_000
    """Replay buffer capacity in transitions (Table I: 5e4)."""
    batch_size: int = 256
    """Transitions per gradient update (Table I); PPO: minibatch size."""
    updates_per_frame: float = 0.03
    """Gradient updates per collected env frame (one frame = one step of one env)."""
    warmup_frames: int = 2_000
    """Env frames collected with uniform random actions before the first update."""
    grad_clip: float | None = 10.0
    """Max global gradient norm per optimiser (``None``: no clipping)."""
    reward_scale: float = 1.0e-2
    """Factor on the env reward inside the losses (the paper's rewards are O(1e3) per step, O(10)
    after scaling); logged rewards stay in the env's units."""
    loss_function: str = "l2"
    """Critic regression loss: ``l2`` (eqs 38-39) or ``smooth_l1``."""
    n_step: int = 1
    """SAC family: critic targets over n env steps (n-step returns, cut at episode ends and at
    the collector batch's end); 1 is eq 38's one-step target."""
    fast_update: bool = False
    """SAC family: the same update (SACLoss, the same initial weights and replay draws; losses
    equal to float rounding) with less overhead: per-agent networks as stacked weights applied by
    batched matrix products (:class:`uwmarl.rl.nets.StackedMLP`) instead of MultiAgentMLP's
    vmapped functional calls, fused Adam, replay rows indexed directly, foreach gradient
    clipping. Its checkpoints hold the stacked networks (a checkpoint records the switch)."""
    fused_critics: bool = False
    """SAC family, with ``fast_update``: the twin critics evaluated in one call of the stacked
    networks, both twins' weights as one batched product per layer, instead of SACLoss's
    ``vmap`` over the twins (:class:`uwmarl.rl.learner.FusedTwinSACLoss`). The same update to
    float rounding, not bit-equal to ``fast_update`` alone (so a recipe's run changes in its
    last bits when it is switched); checkpoints are interchangeable. PPO has no twin critics and
    trains the same with or without it (as with ``fast_update``), so a recipe that sets it runs
    every algorithm."""
    compile: bool = False
    """SAC family: the update's forward pass (batch preparation and SACLoss; the backward runs
    the compiled backward) under ``torch.compile(dynamic=False)``; the optimiser steps and the
    soft update stay eager. Losses equal to the eager ones within float tolerance; the first
    update compiles (about a minute on a CPU), and a compiler failure is a one-line error. On
    the project's CPU it does not pay (README, "Speed"); it is meant for GPUs."""
    matmul_precision: str = "highest"
    """Float32 matrix-product precision of the gradient update (forward and backward of the
    losses; every algorithm): ``highest`` (exact float32), ``high`` (TF32 on CUDA, float32 on a
    CPU) or ``medium`` (bfloat16 products, float32 accumulation and weights: on CUDA, and on CPUs
    with bfloat16 matrix units such as AMX; README, "Speed"). Acting, evaluation and the env
    stay at the process's precision. Below ``highest`` the losses differ from the exact ones by
    the products' rounding (bfloat16: ~1e-2 relative), so runs are no longer bit-equal across
    the switch."""
    actor_ema: float | None = None
    """Also keep a Polyak average of the actor's weights, ``w_avg <- (1 - r) w_avg + r w``
    after every update (PPO: every minibatch step) at this rate r (1e-3: an average over ~1000
    updates, two epochs of the SAC recipes): the deployed policy (in-training evaluation and
    selection, ``uwmarl-eval``, the suite, the pipeline), while the learned actor keeps
    collecting and training. ``null``: the learned actor is deployed."""
    # --- on-policy (PPO) only
    clip_epsilon: float = 0.2
    """PPO ratio clip."""
    gae_lambda: float = 0.95
    """GAE lambda."""
    ppo_epochs: int = 10
    """Passes over each collected batch."""
    entropy_coef: float = 1.0e-3
    """PPO entropy bonus."""
    critic_coef: float = 1.0
    """PPO value-loss weight."""

    RANGES: ClassVar[dict[str, str]] = {
        "n_agents": "[1,8]", "hidden": "[1,)", "depth": "[1,)", "lr": "(0,)", "gamma": "[0,1]",
        "tau": "(0,1]", "alpha": "(0,)", "buffer_size": "[1,)", "batch_size": "[1,)",
        "updates_per_frame": "[0,)", "warmup_frames": "[0,)", "grad_clip": "(0,)",
        "reward_scale": "(0,)", "n_step": "[1,)", "actor_ema": "(0,1]", "clip_epsilon": "(0,)",
        "gae_lambda": "[0,1]", "ppo_epochs": "[1,)", "entropy_coef": "[0,)",
        "critic_coef": "[0,)"}  # fmt: skip


@dataclass
class TrainConfig:
    """The training loop: budget, parallel envs, evaluation cadence, logging, checkpoints.

    An epoch is ``num_envs * steps_per_epoch`` env frames. Every epoch starts with fresh episodes
    from a generator seeded by (seed, epoch), which makes an epoch boundary a complete restart
    point: a resumed run continues exactly as an uninterrupted one.
    """

    epochs: int = 100
    """Training epochs (Table I)."""
    num_envs: int = 16
    """Parallel (vectorised) envs B in the collector."""
    steps_per_epoch: int = 500
    """Env steps per env per epoch (500 = one full episode of the paper scenario)."""
    steps_per_batch: int = 50
    """Env steps per env per collector batch; updates run after each batch."""
    warmup_policy: str = "random"
    """Behaviour of the off-policy warm-up frames: ``random`` (uniform actions) or ``heuristic``
    (the scripted tracker plus N(0, ``warmup_noise``^2) action noise: demonstrations in the
    replay buffer, the actor still starts from scratch)."""
    warmup_noise: float = 0.3
    """Action noise std of the ``heuristic`` warm-up behaviour."""
    eval_every: int = 5
    """Evaluate the deterministic policy every k epochs (and after the last); 0 = never."""
    eval_seeds: int = 1
    """Batches of ``eval.episodes`` per in-training evaluation, from seeds ``eval.seed ..
    eval.seed + eval_seeds - 1`` (the training scenario without respawns)."""
    select: str | None = None
    """Checkpoint selection: also keep ``best.pt``, the checkpoint whose in-training evaluation
    scored highest by this rule (``track``: track ratio; ``safe_track``: track ratio less one per
    contact and per site exit; ``uwmarl.rl.train.SELECTION``); ``null``: only the last one."""
    figure_every: int = 5
    """Write an eval trajectory figure to TensorBoard every k epochs (0 = never; 5: every eval)."""
    snapshot_every: int = 0
    """Also keep the policy every k epochs as ``snapshots/epoch_<k>.pt`` (0 = never): the
    networks without optimisers or replay buffer (under 1 MB at the recipes' sizes against
    ~33 MB for ``checkpoint.pt`` with its buffer), for evaluating one run at several budgets
    (``uwmarl-eval checkpoint=...``); a snapshot does not resume."""
    average_from: int | None = None
    """Deploy a weight average: at the end of training, the uniform average of the run's
    snapshots from this epoch to the last (``snapshot_every`` sets which exist) is written as
    ``averaged.pt``, the policy the pipeline evaluates (the same average as ``uwmarl-average
    run=<run> first_epoch=k``); ``null``: deploy ``checkpoint.pt`` (or ``best.pt``)."""
    threads: int = 1
    """torch threads (intra-op); 1 is fastest on a small, shared CPU."""
    progress: bool = True
    """Show a progress bar (frames, reward, speed)."""

    RANGES: ClassVar[dict[str, str]] = {
        "epochs": "[1,)", "num_envs": "[1,)", "steps_per_epoch": "[1,)", "steps_per_batch": "[1,)",
        "warmup_noise": "[0,)", "eval_every": "[0,)", "eval_seeds": "[1,)", "figure_every": "[0,)",
        "snapshot_every": "[0,)", "average_from": "[1,)", "threads": "[1,)"}  # fmt: skip


@dataclass
class EvalConfig:
    """Deterministic evaluation episodes (no target respawns): in training and ``uwmarl-eval``."""

    episodes: int = 8
    """Episodes, run as one batch of parallel envs."""
    seed: int = 10_000
    """Seed of the evaluation env's generator; held out from training (epoch seeds differ)."""
    seeds: int = 3
    """``uwmarl-eval``: batches from seeds ``seed .. seed + seeds - 1`` (training evaluates
    ``seed`` only)."""
    max_steps: int | None = None
    """Episode horizon in steps (``None``: ``env.max_steps``)."""

    RANGES: ClassVar[dict[str, str]] = {"episodes": "[1,)", "seed": "[0,)", "seeds": "[1,)",
                                        "max_steps": "[1,)"}  # fmt: skip


@dataclass
class SuiteConfig:
    """Which scenarios, how many episodes, and the held-out settings they use."""

    name: str = "default"
    """Label of the suite (the ``conf/suite/<name>.yaml`` option)."""
    scenarios: list[str] = field(default_factory=lambda: [
        "table1", "table1_disturbed", "random_starts", "evasive", "layouts"])  # fmt: skip
    """Registered scenario names, run in this order."""
    episodes: int = 24
    """Episodes per scenario (>= 2 for a CI; run as parallel envs)."""
    seed: int = 50_000
    """Base seed of the suite's streams (held out: training and in-training evaluation use
    other streams)."""
    horizon: int | None = None
    """Steps per episode (``None``: ``env.max_steps``)."""
    current_mps: list[float] = field(default_factory=lambda: [0.2, -0.1])
    """``table1_disturbed``: constant current (east, north) in m/s (training: 0.1, -0.05)."""
    force_noise_std: list[float] = field(default_factory=lambda: [30.0, 30.0, 10.0])
    """``table1_disturbed``: random-force std per step, N / N / N m (training: 5, 5, 2)."""
    evasive_speed_mps: float = 1.5
    """``evasive``: target speed in m/s."""
    flee_radius_m: float = 8.0
    """``evasive``: the target flees the nearest AUV inside this radius (m)."""
    n_layouts: int = 8
    """``layouts``: obstacle layouts drawn (episodes are split evenly over them)."""
    layout_min_shift_m: float = 5.0
    """``layouts``: mean distance (best matching) of each layout from the base layout, at least."""
    layout_min_gap_m: float = 6.0
    """``layouts``: surface-to-surface gap between obstacles (and to the walls), at least (m)."""
    n_agents: int | None = None
    """Reference policies: AUV count (``None``: ``env.n_agents``); checkpoints use their own."""

    RANGES: ClassVar[dict[str, str]] = {
        "episodes": "[2,)", "seed": "[0,)", "horizon": "[1,)", "force_noise_std": "[0,)",
        "evasive_speed_mps": "(0,)", "flee_radius_m": "(0,)", "n_layouts": "[1,)",
        "layout_min_shift_m": "[0,)", "layout_min_gap_m": "(0,)", "n_agents": "[1,8]"}  # fmt: skip


register("algorithm", AlgorithmConfig)
register("train", TrainConfig)
register("eval", EvalConfig)
register("suite", SuiteConfig)
