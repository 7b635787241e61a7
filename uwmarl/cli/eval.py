"""``uwmarl-eval``: deterministic episodes of a trained policy or a reference policy.

    uwmarl-eval checkpoint=outputs/train/<time>/checkpoint.pt
    uwmarl-eval checkpoint=PATH env.random_start=true env.target.motion=evasive eval.seeds=5
    uwmarl-eval policy=heuristic                        # reference rows, same metrics
    uwmarl-eval policy=random env.n_agents=1

Any ``env.*`` override applies (obstacles, starts, target motion, target source); the AUV count of
a checkpoint is the one it was trained with. Episodes run without target respawns
(``capture_reset=False``), ``eval.episodes`` per seed over ``eval.seeds`` seeds from ``eval.seed``.
Writes ``metrics.json`` (flat means over all episodes, see :mod:`uwmarl.rl.metrics`),
``episodes.json`` (one row per episode) and ``trajectory.png`` (first episode).
"""

from __future__ import annotations

import torch
from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.config import to_object
from uwmarl.envs import AUVTrackingEnv
from uwmarl.rl.config import AlgorithmConfig
from uwmarl.rl.evaluate import REFERENCE_POLICIES, eval_env_config, seeded_episode_rows
from uwmarl.rl.metrics import ci95, summarise
from uwmarl.rl.registry import build_learner
from uwmarl.rl.train import load_checkpoint, spec_sizes, trained_action_space
from uwmarl.utils import ConfigError
from uwmarl.utils.io import atomic_write_json


def checkpoint_policy(path, env_cfg, num_envs: int):
    """(env, deterministic actor, algorithm name) for a training checkpoint, on ``env_cfg`` with the
    checkpoint's AUV count and action space. ConfigError if the observation layout differs from
    training."""
    state = load_checkpoint(path)
    trained = state["env"]
    n = trained["n_agents"]
    mode, scale = trained_action_space(state)
    env = AUVTrackingEnv(
        eval_env_config(env_cfg, n_agents=n, action_mode=mode, residual_scale=scale),
        num_envs=num_envs,
    )
    obs_dim, action_spec = spec_sizes(env)
    want = 10 + 3 * (n - 1) + 4 * len(trained["obstacles_m"])
    if obs_dim != want:
        raise ConfigError(
            f"checkpoint {path} was trained with {len(trained['obstacles_m'])} obstacles "
            f"(D_obs = {want}); env.obstacles_m gives D_obs = {obs_dim}"
        )
    algo = AlgorithmConfig(**state["algorithm"])
    learner = build_learner(algo, obs_dim=obs_dim, action_spec=action_spec, n_agents=n)
    learner.loss.load_state_dict(state["learner"]["loss"])
    return env, learner.actor, algo.name


def task(cfg: DictConfig) -> None:
    env_cfg, ecfg = to_object(cfg.env), to_object(cfg.eval)
    torch.set_num_threads(int(cfg.train.threads))
    policy_name = str(cfg.policy)
    if policy_name == "checkpoint":
        if not cfg.checkpoint:
            raise ConfigError("checkpoint= is required with policy=checkpoint "
                              f"(or policy={'|'.join(REFERENCE_POLICIES)})")  # fmt: skip
        env, policy, label = checkpoint_policy(cfg.checkpoint, env_cfg, ecfg.episodes)
    elif policy_name in REFERENCE_POLICIES:
        env = AUVTrackingEnv(eval_env_config(env_cfg, n_agents=env_cfg.n_agents),
                             num_envs=ecfg.episodes)  # fmt: skip
        policy, label = REFERENCE_POLICIES[policy_name](env, ecfg.seed), policy_name
    else:
        raise ConfigError(f"policy={policy_name!r}: use checkpoint, "
                          f"{', '.join(REFERENCE_POLICIES)}")  # fmt: skip
    if ecfg.seeds < 1 or ecfg.episodes < 1:
        raise ConfigError("eval.seeds and eval.episodes must be >= 1")
    horizon = ecfg.max_steps or env_cfg.max_steps
    rows, first = seeded_episode_rows(env, policy, horizon=horizon, seed=ecfg.seed,
                                      seeds=ecfg.seeds)
    out = run_dir()
    metrics = {"policy": label, "n_agents": env.n_agents, "seeds": ecfg.seeds,
               "horizon_steps": horizon, **summarise(rows), **ci95(rows)}  # fmt: skip
    metrics = {k: (None if isinstance(v, float) and v != v else v) for k, v in metrics.items()}
    atomic_write_json(out / "metrics.json", metrics)
    atomic_write_json(out / "episodes.json", [
        {k: (None if v != v else v) for k, v in r.items()} for r in rows])  # fmt: skip
    from uwmarl.envs.render import render_episode

    render_episode(first, env.scene(), png=out / "trajectory.png")
    print(f"{label}: {len(rows)} episodes, team reward {metrics['team_reward']:.4g}, "
          f"track ratio {metrics['track_ratio']:.3f} (all {metrics['track_ratio_all']:.3f}), "
          f"collisions/episode {metrics['collisions']:.2f}")  # fmt: skip


main = cli(task, config_name="uwmarl_eval")

if __name__ == "__main__":
    main()
