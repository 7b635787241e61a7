"""``uwmarl-eval``: deterministic episodes of a trained policy or a reference policy.

    uwmarl-eval checkpoint=outputs/train/<time>/checkpoint.pt
    uwmarl-eval checkpoint=PATH env.random_start=true env.target.motion=evasive eval.seeds=5
    uwmarl-eval policy=heuristic                        # reference rows, same metrics
    uwmarl-eval policy=random env.n_agents=1
    uwmarl-eval suite=default checkpoint=PATH           # the held-out evaluation suite
    uwmarl-eval suite=default policy=heuristic          # its reference rows

Any ``env.*`` override applies (obstacles, starts, target motion, target source); the AUV count of
a checkpoint is the one it was trained with. Episodes run without target respawns
(``capture_reset=False``), ``eval.episodes`` per seed over ``eval.seeds`` seeds from ``eval.seed``.
Writes ``metrics.json`` (flat means over all episodes, see :mod:`uwmarl.rl.metrics`),
``episodes.json`` (one row per episode) and ``trajectory.png`` (first episode).

With ``suite=<name>`` (``conf/suite/``) it runs the suite's scenarios on the ``env`` base config
(default ``env=paper``, Table I) instead, see :mod:`uwmarl.rl.suite`, and writes ``suite.md`` (the
table), ``suite.json`` (flat, ``<scenario>/<metric>`` and ``<scenario>/<metric>_ci95``),
``suite_rows.json`` and ``trajectory_<scenario>.png`` (its episode in ``trajectory_<scenario>.npz``,
:func:`uwmarl.envs.render.load_episode`). ``checkpoints=[A,B,C]`` (one checkpoint per
training seed) runs the suite for each and adds, per scenario, the mean and 95 % CI over seeds.
"""

from __future__ import annotations

import torch
from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.config import to_object
from uwmarl.rl.evaluate import seeded_episode_rows
from uwmarl.rl.metrics import ci95, summarise
from uwmarl.rl.suite import (
    REFERENCE_POLICIES,
    PolicyUnderTest,
    across_seeds,
    checkpoint_policy_under_test,
    markdown_table,
    policy_env,
    reference_policy_under_test,
    run_suite,
)
from uwmarl.utils import ConfigError
from uwmarl.utils.io import atomic_write_json, atomic_write_text


def checkpoint_policy(path, env_cfg, num_envs: int):
    """(env, deterministic actor, algorithm name) for a training checkpoint on ``env_cfg``, with
    the checkpoint's AUV count and action space (ConfigError if its obstacle count differs)."""
    pol = checkpoint_policy_under_test(path)
    env = policy_env(pol, env_cfg, num_envs)
    return env, pol.make(env), pol.label


def policy_under_test(cfg: DictConfig, n_agents: int) -> PolicyUnderTest:
    """The ``policy`` / ``checkpoint`` keys as a policy to evaluate."""
    name = str(cfg.policy)
    if name == "checkpoint":
        if not cfg.checkpoint:
            raise ConfigError("checkpoint= is required with policy=checkpoint "
                              f"(or policy={'|'.join(REFERENCE_POLICIES)})")  # fmt: skip
        return checkpoint_policy_under_test(cfg.checkpoint)
    if name in REFERENCE_POLICIES:
        return reference_policy_under_test(name, n_agents)
    raise ConfigError(f"policy={name!r}: use checkpoint, {', '.join(REFERENCE_POLICIES)}")


def _nan_free(d: dict) -> dict:
    return {k: (None if isinstance(v, float) and v != v else v) for k, v in d.items()}


def suite_task(cfg: DictConfig, env_cfg) -> None:
    """``suite=<name>``: every scenario of the suite; writes suite.md, suite.json, figures."""
    from uwmarl.envs.render import episode_from_rollout, render_episode, save_episode

    s = to_object(cfg.suite)
    out = run_dir()
    paths = list(cfg.get("checkpoints") or [])
    if paths:  # several training seeds: every seed's rows and the mean +- CI over seeds
        per_seed = []
        for i, path in enumerate(paths):
            pol = checkpoint_policy_under_test(path)
            print(f"-- {path}")
            rows, _, _ = run_suite(pol, env_cfg, s, log=print)
            for r in rows:
                r["policy"] = f"{pol.label} #{i}"
            per_seed.append(rows)
        mean = across_seeds(per_seed, f"{pol.label}, {len(paths)} seeds")
        rows = [r for group in zip(*per_seed, mean) for r in group]
        atomic_write_json(out / "suite_rows.json", {"checkpoints": paths, "rows": rows})
        atomic_write_text(out / "suite.md", markdown_table(rows))
        print(markdown_table(rows), end="")
        return
    pol = policy_under_test(cfg, s.n_agents or env_cfg.n_agents)
    rows, flat, rollouts = run_suite(pol, env_cfg, s, log=print)
    meta = {"suite": s.name, "policy": pol.label, "source": pol.source, "n_agents": pol.n_agents,
            "seed": s.seed}  # fmt: skip
    atomic_write_json(out / "suite.json", {**meta, **flat})
    atomic_write_json(out / "suite_rows.json", rows)
    atomic_write_text(out / "suite.md", markdown_table(rows))
    for name, (td, scene) in rollouts.items():
        render_episode(td, scene, png=out / f"trajectory_{name}.png")
        save_episode(out / f"trajectory_{name}.npz", episode_from_rollout(td), scene)
    print(markdown_table(rows), end="")


def task(cfg: DictConfig) -> None:
    env_cfg, ecfg = to_object(cfg.env), to_object(cfg.eval)
    torch.set_num_threads(int(cfg.train.threads))
    if cfg.get("suite") is not None:
        return suite_task(cfg, env_cfg)
    if ecfg.seeds < 1:
        raise ConfigError(f"eval.seeds={ecfg.seeds} must be >= 1")
    if ecfg.episodes < 1:
        raise ConfigError(f"eval.episodes={ecfg.episodes} must be >= 1")
    if ecfg.max_steps is not None and ecfg.max_steps < 1:
        raise ConfigError(f"eval.max_steps={ecfg.max_steps} must be >= 1")
    pol = policy_under_test(cfg, env_cfg.n_agents)
    env = policy_env(pol, env_cfg, ecfg.episodes)
    policy, label = pol.make(env), pol.label
    horizon = ecfg.max_steps or env_cfg.max_steps
    rows, first = seeded_episode_rows(env, policy, horizon=horizon, seed=ecfg.seed,
                                      seeds=ecfg.seeds)
    out = run_dir()
    metrics = _nan_free({"policy": label, "n_agents": env.n_agents, "seeds": ecfg.seeds,
                         "horizon_steps": horizon, **summarise(rows), **ci95(rows)})  # fmt: skip
    atomic_write_json(out / "metrics.json", metrics)
    atomic_write_json(out / "episodes.json", [_nan_free(r) for r in rows])
    from uwmarl.envs.render import render_episode

    render_episode(first, env.scene(), png=out / "trajectory.png")
    print(f"{label}: {len(rows)} episodes, team reward {metrics['team_reward']:.4g}, "
          f"track ratio {metrics['track_ratio']:.3f} (all {metrics['track_ratio_all']:.3f}), "
          f"collisions/episode {metrics['collisions']:.2f}")  # fmt: skip


main = cli(task, config_name="uwmarl_eval")

if __name__ == "__main__":
    main()
