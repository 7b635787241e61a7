"""Deterministic evaluation episodes and reference policies (heuristic tracker, random).

:func:`run_episodes` runs one batch of B episodes for ``horizon`` steps and keeps, for each env, its
first episode only (steps after its first ``done`` are masked), so a termination shortens the
tracked time instead of starting a fresh, easier episode. Target respawns are the env config's
business; evaluation envs are built with ``capture_reset=False`` (:func:`eval_env_config`).
"""

from __future__ import annotations

import dataclasses

import torch
from tensordict import TensorDictBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from uwmarl.envs import AUVTrackingEnv, HeuristicTracker
from uwmarl.keys import ACTION
from uwmarl.rl.metrics import EpisodeStats, summarise


def eval_env_config(env_cfg, *, n_agents: int, action_mode: str = "direct",
                    residual_scale: float | None = None):
    """The evaluation variant of an env config: N AUVs, no target respawn, and the action space of
    the policy under test (a checkpoint's own ``action_mode`` / ``residual_scale``; ``direct`` for
    the reference policies, which output forces themselves)."""
    scale = env_cfg.residual_scale if residual_scale is None else residual_scale
    return dataclasses.replace(env_cfg, n_agents=n_agents, capture_reset=False,
                               action_mode=action_mode, residual_scale=scale)


class RandomPolicy:
    """Uniform actions in the box from its own generator (reproducible per seed)."""

    def __init__(self, n_agents: int, act_dim: int = 2, seed: int = 0) -> None:
        self.shape = (n_agents, act_dim)
        self.rng = torch.Generator().manual_seed(seed)

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        td.set(ACTION, torch.rand(*td.batch_size, *self.shape, generator=self.rng) * 2 - 1)
        return td


class NoisyPolicy:
    """``policy`` plus Gaussian action noise of std ``std`` (global RNG), clipped to the box: a
    scripted tracker turned into exploratory warm-up data for an off-policy learner."""

    def __init__(self, policy, std: float) -> None:
        self.policy, self.std = policy, std

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        td = self.policy(td)
        a = td.get(ACTION)
        td.set(ACTION, (a + self.std * torch.randn_like(a)).clamp(-1.0, 1.0))
        return td


#: reference policies by name: ``(env, seed) -> policy``
REFERENCE_POLICIES = {
    "heuristic": lambda env, seed: HeuristicTracker(env),
    "random": lambda env, seed: RandomPolicy(env.n_agents, seed=seed),
}

#: warm-up behaviours of an off-policy learner by ``train.warmup_policy``:
#: ``(env, noise_std) -> policy``, or ``None`` for the learner's uniform random actions
WARMUP = {
    "random": None,
    "heuristic": lambda env, std: NoisyPolicy(HeuristicTracker(env), std),
}


def run_episodes(env: AUVTrackingEnv, policy, *, horizon: int, seed: int):
    """B = ``env.batch_size`` episodes of ``horizon`` steps from seed ``seed``.

    Returns ``(metrics, rollout)``: flat means of :mod:`uwmarl.rl.metrics` (prefix-free) and the
    rollout tensordict (B, T) for figures.
    """
    rows, td = episode_rows(env, policy, horizon=horizon, seed=seed)
    return summarise(rows), td


def seeded_episode_rows(env: AUVTrackingEnv, policy, *, horizon: int, seed: int, seeds: int):
    """:func:`episode_rows` for ``seeds`` consecutive seeds from ``seed``: (all rows, the first
    seed's rollout)."""
    rows, first = [], None
    for k in range(seeds):
        r, td = episode_rows(env, policy, horizon=horizon, seed=seed + k)
        rows += r
        first = td if first is None else first
    return rows, first


def episode_rows(env: AUVTrackingEnv, policy, *, horizon: int, seed: int):
    """As :func:`run_episodes`, but the per-episode metric rows instead of their means (the
    rollout, run on the env's device, is returned on the CPU)."""
    env.set_seed(seed)
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.rollout(horizon, policy, break_when_any_done=False, auto_reset=True).cpu()
    b = env.batch_size[0]
    cfg = env.config
    stats = EpisodeStats(b, env.n_agents, target_distance_m=cfg.target_distance_m,
                         radius_m=cfg.auv.radius_m, dt_s=cfg.auv.dt_s, horizon=horizon)
    done = td.get(("next", "done")).reshape(b, -1)
    # alive at t: no done before t (the done step itself still counts)
    before = torch.cat([torch.zeros(b, 1, dtype=torch.bool), done[:, :-1]], 1).cumsum(1) > 0
    for t in range(td.shape[1]):
        stats.step(td[:, t], alive=~before[:, t])
    stats.close_all()
    return stats.rows, td


def evaluate_report(policy, env_cfg, ecfg, out, device: torch.device | str = "cpu") -> dict:
    """``ecfg.episodes`` deterministic episodes per seed over ``ecfg.seeds`` seeds of a policy
    under test (:class:`uwmarl.rl.suite.PolicyUnderTest`) on ``env_cfg`` (env on ``device``,
    the policy's), written into the folder ``out``: ``metrics.json`` (flat means and
    ``<metric>_ci95``; returned), ``episodes.json``, ``trajectory.png`` (first episode)."""
    from uwmarl.envs.render import render_episode
    from uwmarl.rl.metrics import ci95
    from uwmarl.rl.suite import policy_env
    from uwmarl.utils import ConfigError
    from uwmarl.utils.io import atomic_write_json, json_safe

    if ecfg.seeds < 1:
        raise ConfigError(f"eval.seeds={ecfg.seeds} must be >= 1")
    if ecfg.episodes < 1:
        raise ConfigError(f"eval.episodes={ecfg.episodes} must be >= 1")
    if ecfg.max_steps is not None and ecfg.max_steps < 1:
        raise ConfigError(f"eval.max_steps={ecfg.max_steps} must be >= 1")
    env = policy_env(policy, env_cfg, ecfg.episodes, device=device)
    horizon = ecfg.max_steps or env_cfg.max_steps
    rows, first = seeded_episode_rows(env, policy.make(env), horizon=horizon, seed=ecfg.seed,
                                      seeds=ecfg.seeds)  # fmt: skip
    metrics = json_safe({"policy": policy.label, "n_agents": env.n_agents, "seeds": ecfg.seeds,
                         "horizon_steps": horizon, **summarise(rows),
                         **ci95(rows)})  # fmt: skip
    atomic_write_json(out / "metrics.json", metrics)
    atomic_write_json(out / "episodes.json", [json_safe(r) for r in rows])
    render_episode(first, env.scene(), png=out / "trajectory.png")
    return metrics
