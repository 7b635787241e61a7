"""``uwmarl-pipeline``: the fusion algorithm end to end (Algorithm 1, Fig 8).

1. **Localize.** Train the tracking-site localizer (``data`` / ``physics`` / ``localizer`` groups;
   default ``data=tracking50m physics=shallow20m localizer=cnn``) into ``localizer/``, or reuse
   ``pipeline.localizer_checkpoint``.
2. **Track.** Train the tracking policy (``algorithm`` / ``train`` / ``env`` groups; default MASAC
   on ``env=train``) into ``policy/``, or reuse ``pipeline.policy_checkpoint``.
3. **Fuse.** Run the evaluation suite (``suite`` group, :mod:`uwmarl.rl.suite`) on the paper
   scenario (``pipeline_eval_env``) with the target position from the trained localizer (the
   field of the true target at the same seafloor sensors, eq 16 noise, the network's estimate
   every ``pipeline.refresh_every`` steps), next to the same policy on the true position and the
   heuristic tracker on both.

Writes into the run folder: ``policy/`` (a full ``uwmarl-train`` run folder: ``run.json``,
``tb/``, ``history.json``, ``checkpoint.pt``), ``localizer/``, ``suite.md`` (the table),
``metrics.json`` (flat: ``localizer/...``, ``<variant>/<scenario>/<metric>`` for the variants
``fused``, ``truth``, ``heuristic_fused``, ``heuristic_truth``), ``trajectory.png`` (the fused
Table I episode, as Fig 8; the episode itself in ``trajectory.npz``) and ``trajectory.gif``.

    uwmarl-pipeline                                  # ~30-45 min on 2 CPU cores
    uwmarl-pipeline profile=quick                    # smoke run, ~1 min
    uwmarl-pipeline pipeline.localizer_checkpoint=PATH pipeline.policy_checkpoint=PATH
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import torch
from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.config import register, to_object
from uwmarl.utils import ConfigError
from uwmarl.utils.io import atomic_write_bytes, atomic_write_json, atomic_write_text


@dataclass
class PipelineConfig:
    """What the fusion run reuses and how it evaluates."""

    localizer_checkpoint: str | None = None
    """``checkpoints/best.pt`` of a ``uwmarl-localize`` run to reuse; ``None`` trains one."""
    policy_checkpoint: str | None = None
    """``checkpoint.pt`` of a ``uwmarl-train`` run to reuse; ``None`` trains one."""
    localizer_epochs: int | None = 15
    """Epochs of the localizer run (``None``: ``localizer.epochs``)."""
    localizer_n_train: int | None = 50_000
    """Training positions of the localizer run (``None``: ``data.n_train``)."""
    refresh_every: int = 1
    """Env steps between localizer estimates (the estimate is held in between)."""
    suite_episodes: int | None = None
    """Episodes per suite scenario (``None``: ``suite.episodes``; ``profile=quick`` shrinks it)."""
    suite_horizon: int | None = None
    """Steps per suite episode (``None``: ``suite.horizon``; ``profile=quick`` shrinks it)."""

    threads: int = 1
    """torch threads for every stage."""

    RANGES: ClassVar[dict[str, str]] = {
        "localizer_epochs": "[1,)", "localizer_n_train": "[1,)", "refresh_every": "[1,)",
        "threads": "[1,)", "suite_episodes": "[2,)", "suite_horizon": "[1,)"}  # fmt: skip


register("pipeline", PipelineConfig)


def localizer_checkpoint(cfg: DictConfig, out: Path) -> tuple[str, dict]:
    """Train the stage-1 localizer into ``out`` (or reuse one); (checkpoint path, metrics)."""
    pipe = to_object(cfg.pipeline)
    if pipe.localizer_checkpoint:
        return str(pipe.localizer_checkpoint), {}
    from uwmarl.localization.pipeline import DataPlan, train_from_config

    loc, data = to_object(cfg.localizer), to_object(cfg.data)
    if pipe.localizer_epochs is not None:
        loc = dataclasses.replace(loc, epochs=pipe.localizer_epochs)
    if pipe.localizer_n_train is not None:
        data = dataclasses.replace(data, n_train=pipe.localizer_n_train)
    plan = DataPlan.from_config(data, to_object(cfg.physics))
    metrics = train_from_config(loc, plan, seed=int(cfg.seed), out_dir=out)
    atomic_write_json(out / "metrics.json", metrics)
    return str(out / "checkpoints" / "best.pt"), metrics


def policy_checkpoint(cfg: DictConfig, out: Path) -> str:
    """Train the stage-2 policy into ``out`` (or reuse one); the checkpoint path. The run folder
    is the one ``uwmarl-train`` writes (TensorBoard, ``run.json``, history, checkpoint)."""
    pipe = to_object(cfg.pipeline)
    if pipe.policy_checkpoint:
        return str(pipe.policy_checkpoint)
    from uwmarl.rl.train import train_run

    train_run(to_object(cfg.algorithm), to_object(cfg.env), to_object(cfg.train),
              to_object(cfg.eval), seed=int(cfg.seed), out_dir=out)  # fmt: skip
    return str(out / "checkpoint.pt")


def check_sites(cfg: DictConfig):
    """The evaluation env config, after checking that the localizer's site is the tracking site."""
    from uwmarl.envs.config import EnvConfig

    base = to_object(cfg.pipeline_eval_env)
    if not isinstance(base, EnvConfig):
        raise ConfigError("pipeline_eval_env must be an env config")
    site = [float(v) for v in to_object(cfg.data).site_m]
    if site != [float(v) for v in base.site_m]:
        raise ConfigError(f"data.site_m {site} must equal the tracking site "
                          f"env.site_m {list(base.site_m)} (use data=tracking50m)")  # fmt: skip
    return base


def fused_env_config(cfg: DictConfig, loc_ckpt: str):
    """``pipeline_eval_env`` with the target source: the trained localizer on the data sensors."""
    from uwmarl.envs.config import LocalizerConfig, SourceConfig

    base = check_sites(cfg)
    data, phys = to_object(cfg.data), to_object(cfg.physics)
    loc = LocalizerConfig(
        physics=phys, n_lines=data.n_lines, sensors_per_line=data.sensors_per_line,
        noise_eta=data.noise_eta, noise_floor_v_per_m=data.noise_floor_v_per_m,
        refresh_every=to_object(cfg.pipeline).refresh_every, estimator="trained",
        checkpoint=loc_ckpt,
    )  # fmt: skip
    return dataclasses.replace(base, source=SourceConfig(kind="localizer", localizer=loc))


def task(cfg: DictConfig) -> None:
    from uwmarl.envs.render import render_episode
    from uwmarl.rl.suite import (
        checkpoint_policy_under_test,
        markdown_table,
        reference_policy_under_test,
        run_suite,
    )

    pipe = to_object(cfg.pipeline)
    suite = to_object(cfg.suite)
    if pipe.suite_episodes is not None:
        suite = dataclasses.replace(suite, episodes=pipe.suite_episodes)
    if pipe.suite_horizon is not None:
        suite = dataclasses.replace(suite, horizon=pipe.suite_horizon)
    torch.set_num_threads(pipe.threads)
    out = run_dir()
    check_sites(cfg)  # before any training
    loc_ckpt, loc_metrics = localizer_checkpoint(cfg, out / "localizer")
    fused_cfg = fused_env_config(cfg, loc_ckpt)  # checks the sensor layout before the policy
    pol_ckpt = policy_checkpoint(cfg, out / "policy")
    truth_cfg = dataclasses.replace(fused_cfg, source=to_object(cfg.pipeline_eval_env).source)
    pol = checkpoint_policy_under_test(pol_ckpt)
    heur = reference_policy_under_test("heuristic", pol.n_agents)
    keep = ("test/accuracy", "test/err_mean_median_m", "test/err_mean_p90_m",
            "test/err_mean_rmse_m", "crlb/rmse_m")  # fmt: skip
    metrics = {"localizer_checkpoint": loc_ckpt, "policy_checkpoint": pol_ckpt,
               "refresh_every": pipe.refresh_every,
               **{f"localizer/{k}": loc_metrics[k] for k in keep if k in loc_metrics}}  # fmt: skip
    tables, fig = [], None
    for variant, policy, env_cfg in (("fused", pol, fused_cfg), ("truth", pol, truth_cfg),
                                     ("heuristic_fused", heur, fused_cfg),
                                     ("heuristic_truth", heur, truth_cfg)):  # fmt: skip
        print(f"-- {variant}")
        rows, flat, rollouts = run_suite(policy, env_cfg, suite, log=print)
        for r in rows:
            r["policy"] = f"{policy.label} ({'localizer' if 'fused' in variant else 'truth'})"
        tables += rows
        metrics.update({f"{variant}/{k}": v for k, v in flat.items()})
        if variant == "fused" and "table1" in rollouts:
            fig = rollouts["table1"]
    metrics = {k: (None if isinstance(v, float) and v != v else v) for k, v in metrics.items()}
    atomic_write_json(out / "metrics.json", metrics)
    tables.sort(key=lambda r: suite.scenarios.index(r["scenario"]))
    table = markdown_table(tables)
    atomic_write_text(out / "suite.md", table)
    if fig is not None:
        from uwmarl.envs.render import episode_from_rollout, fig8_figure, png_bytes, save_episode

        episode = episode_from_rollout(fig[0])
        title = f"Fig 8: {pol.label} with the trained localizer (Table I)"
        figure = fig8_figure(fig[1], episode, dt_s=fused_cfg.auv.dt_s, title=title)
        atomic_write_bytes(out / "trajectory.png", png_bytes(figure))
        save_episode(out / "trajectory.npz", episode, fig[1], dt_s=fused_cfg.auv.dt_s, title=title)
        render_episode(fig[0], fig[1], gif=out / "trajectory.gif", every=10)
    print(table, end="")


main = cli(task, config_name="uwmarl_pipeline")

if __name__ == "__main__":
    main()
