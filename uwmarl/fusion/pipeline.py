"""Algorithm 1 end to end: train the localizer, train the trackers, evaluate the fused policy.

1. **Localize.** Train the tracking-site localizer (stage 1) into ``localizer/``, or reuse
   ``pipeline.localizer_checkpoint``.
2. **Track.** Train the tracking policy (stage 2; a full ``uwmarl-train`` run folder) into
   ``policy/``, reuse ``pipeline.policy_checkpoint``, or continue an interrupted policy stage
   (``pipeline.policy_resume``).
3. **Fuse.** Run the evaluation suite (:mod:`uwmarl.rl.suite`) on the paper scenario with the
   target position from the trained localizer (the field of the true target at the same seafloor
   sensors, eq 16 noise, the network's estimate every ``pipeline.refresh_every`` steps), next to
   the same policy on the true position and the heuristic tracker on both.

Every function takes config objects (dataclasses), never a ``DictConfig``, and the resolved
``device`` (a :class:`torch.device`) as a plain argument.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from pathlib import Path

from uwmarl.envs.config import EnvConfig, LocalizerFeedConfig, SourceConfig
from uwmarl.envs.target_feed import PREDICTORS
from uwmarl.fusion.config import TRAIN_SOURCES
from uwmarl.utils import ConfigError
from uwmarl.utils.io import atomic_write_bytes, atomic_write_json, atomic_write_text, json_safe

#: the localizer metrics the fusion run reports next to the suite
LOCALIZER_KEYS = ("test/accuracy", "test/err_mean_median_m", "test/err_mean_p90_m",
                  "test/err_mean_rmse_m", "crlb/rmse_m")  # fmt: skip
#: (variant, policy "pol" or "heuristic", target source "fused" or "truth"); each k of
#: ``pipeline.extra_refresh`` adds ``fused_r<k>`` and ``heuristic_fused_r<k>`` (:func:`variants`)
VARIANTS = (("fused", "pol", "fused"), ("truth", "pol", "truth"),
            ("heuristic_fused", "heuristic", "fused"), ("heuristic_truth", "heuristic", "truth"))


def variants(pipe) -> tuple[tuple[str, str, str], ...]:
    """:data:`VARIANTS` plus the two fused variants of every extra refresh interval."""
    extra = tuple(v for k in pipe.extra_refresh
                  for v in ((f"fused_r{k}", "pol", f"fused_r{k}"),
                            (f"heuristic_fused_r{k}", "heuristic", f"fused_r{k}")))  # fmt: skip
    return VARIANTS + extra


def check_pipeline(pipe) -> None:
    """One-line errors for the settings the schema's ranges do not cover."""
    if pipe.predict not in PREDICTORS:
        raise ConfigError(f"pipeline.predict={pipe.predict!r}; choose from {list(PREDICTORS)}")
    if pipe.train_source not in TRAIN_SOURCES:
        raise ConfigError(f"pipeline.train_source={pipe.train_source!r}; choose from "
                          f"{list(TRAIN_SOURCES)}")  # fmt: skip
    for i, k in enumerate(pipe.extra_refresh):
        if not isinstance(k, int) or isinstance(k, bool) or k < 1:
            raise ConfigError(f"pipeline.extra_refresh[{i}] must be an integer >= 1, got {k!r}")
    if len(set(pipe.extra_refresh)) != len(pipe.extra_refresh):
        raise ConfigError(f"pipeline.extra_refresh={list(pipe.extra_refresh)} repeats a value")
    if pipe.policy_checkpoint and pipe.policy_resume:
        raise ConfigError("pipeline.policy_checkpoint and pipeline.policy_resume are both set: "
                          "reuse a finished policy or continue an interrupted one, not both")


def train_localizer(pipe, loc, data, physics, *, seed: int, out: Path,
                    device="cpu") -> tuple[str, dict]:
    """Train the stage-1 localizer into ``out`` on ``device`` (or reuse
    ``pipe.localizer_checkpoint``); (checkpoint path, metrics)."""
    if pipe.localizer_checkpoint:
        return str(pipe.localizer_checkpoint), {}
    from uwmarl.localization.experiment import DataPlan, train_from_config

    if pipe.localizer_epochs is not None:
        loc = dataclasses.replace(loc, epochs=pipe.localizer_epochs)
    if pipe.localizer_n_train is not None:
        data = dataclasses.replace(data, n_train=pipe.localizer_n_train)
    plan = DataPlan.from_config(data, physics)
    metrics = train_from_config(loc, plan, seed=seed, out_dir=out, device=device)
    atomic_write_json(out / "metrics.json", metrics)
    return str(out / "checkpoints" / "best.pt"), metrics


def train_policy(pipe, algorithm, env, train, evaluation, *, seed: int, out: Path,
                 device="cpu") -> str:
    """Train the stage-2 policy into ``out`` on ``device`` (or reuse ``pipe.policy_checkpoint``,
    or continue ``pipe.policy_resume``); the deployed policy's path
    (:func:`~uwmarl.rl.train.deployed_file`: the averaged snapshots with ``train.average_from``,
    the selected ``best.pt`` with ``train.select``, else the last checkpoint). The run folder is
    the one ``uwmarl-train`` writes."""
    if pipe.policy_checkpoint:
        return str(pipe.policy_checkpoint)
    from uwmarl.rl.train import deployed_file, train_run

    train_run(algorithm, env, train, evaluation, seed=seed, out_dir=out, device=device,
              resume=pipe.policy_resume or None)  # fmt: skip
    return str(out / deployed_file(train))


def check_sites(base: EnvConfig, data) -> EnvConfig:
    """``base`` (the evaluation env), after checking that the localizer's site is its site."""
    if not isinstance(base, EnvConfig):
        raise ConfigError("pipeline_eval_env must be an env config")
    site = [float(v) for v in data.site_m]
    if site != [float(v) for v in base.site_m]:
        raise ConfigError(f"data.site_m {site} must equal the tracking site "
                          f"env.site_m {list(base.site_m)} (use data=tracking50m)")  # fmt: skip
    return base


def fused_env_config(base: EnvConfig, data, physics, *, refresh_every: int,
                     checkpoint: str, predict: str) -> EnvConfig:
    """``base`` with the target source of Algorithm 1: the trained localizer on the data's
    sensors, earth model and noise, a fix every ``refresh_every`` steps, ``predict`` between."""
    loc = LocalizerFeedConfig(
        physics=physics, n_lines=data.n_lines, sensors_per_line=data.sensors_per_line,
        noise_eta=data.noise_eta, noise_floor_v_per_m=data.noise_floor_v_per_m,
        refresh_every=refresh_every, estimator="trained", checkpoint=checkpoint,
        predict=predict,
    )  # fmt: skip
    return dataclasses.replace(base, source=SourceConfig(kind="localizer", localizer=loc))


def run_fusion(*, pipe, suite, loc, data, physics, algorithm, env, train, evaluation,
               eval_env: EnvConfig, seed: int, out: Path, log=print, device="cpu") -> dict:
    """Algorithm 1 into the run folder ``out`` on ``device`` (both trainings, the suite's envs
    and the policy; the localizer inside the fused env predicts on the CPU); returns the flat
    metrics.

    Writes ``localizer/``, ``policy/``, ``suite.md``, ``metrics.json`` (``localizer/...``,
    ``<variant>/<scenario>/<metric>`` for the :data:`VARIANTS`, and each stage's wall time,
    ``time/localizer_s``, ``time/policy_s``, ``time/fuse_s``, ``time/total_s``: a reused stage
    counts the loading only), and the fused Table I episode as
    Fig 8 (``trajectory.png``, with the estimate error over time; the episode in
    ``trajectory.npz``) and ``trajectory.gif``.
    """
    from uwmarl.rl.suite import (
        checkpoint_policy_under_test,
        markdown_table,
        reference_policy_under_test,
        run_suite,
    )

    if pipe.suite_episodes is not None:
        suite = dataclasses.replace(suite, episodes=pipe.suite_episodes)
    if pipe.suite_horizon is not None:
        suite = dataclasses.replace(suite, horizon=pipe.suite_horizon)
    check_pipeline(pipe)
    check_sites(eval_env, data)  # before any training
    if pipe.train_source == "localizer":
        check_sites(env, data)
    clock = [time.perf_counter()]  # the start, then the end of each stage

    def stage_s() -> float:
        clock.append(time.perf_counter())
        return clock[-1] - clock[-2]

    loc_ckpt, loc_metrics = train_localizer(pipe, loc, data, physics, seed=seed,
                                            out=out / "localizer", device=device)  # fmt: skip
    wall = {"time/localizer_s": stage_s()}
    fused = functools.partial(fused_env_config, data=data, physics=physics,
                              checkpoint=loc_ckpt, predict=pipe.predict)  # fmt: skip
    configs = {"fused": fused(eval_env, refresh_every=pipe.refresh_every)}  # checks the sensors
    configs["truth"] = dataclasses.replace(configs["fused"], source=eval_env.source)
    for k in pipe.extra_refresh:
        configs[f"fused_r{k}"] = fused(eval_env, refresh_every=k)
    if pipe.train_source == "localizer":  # Algorithm 1: the estimate feeds training too
        env = fused(env, refresh_every=pipe.train_refresh_every)
    pol_ckpt = train_policy(pipe, algorithm, env, train, evaluation, seed=seed,
                            out=out / "policy", device=device)  # fmt: skip
    wall["time/policy_s"] = stage_s()
    policies = {"pol": checkpoint_policy_under_test(pol_ckpt, device=device)}
    policies["heuristic"] = reference_policy_under_test("heuristic", policies["pol"].n_agents)
    metrics = {"localizer_checkpoint": loc_ckpt, "policy_checkpoint": pol_ckpt,
               "refresh_every": pipe.refresh_every, "train_source": pipe.train_source,
               "predict": pipe.predict,
               **({"train_refresh_every": pipe.train_refresh_every}
                  if pipe.train_source == "localizer" else {}),
               **{f"localizer/{k}": loc_metrics[k] for k in LOCALIZER_KEYS
                  if k in loc_metrics}}  # fmt: skip
    tables, fig = [], None
    for variant, who, source in variants(pipe):
        log(f"-- {variant}")
        rows, flat, rollouts = run_suite(policies[who], configs[source], suite, log=log,
                                         device=device)  # fmt: skip
        for r in rows:
            r["policy"] = f"{policies[who].label} ({_source_label(source, pipe)})"
        tables += rows
        metrics.update({f"{variant}/{k}": v for k, v in flat.items()})
        if variant == "fused" and "table1" in rollouts:
            fig = rollouts["table1"]
    wall["time/fuse_s"] = stage_s()
    wall["time/total_s"] = clock[-1] - clock[0]
    metrics.update(wall)
    log("wall time: " + ", ".join(f"{k[5:-2]} {v / 60:.1f} min" for k, v in wall.items()))
    metrics = json_safe(metrics)
    atomic_write_json(out / "metrics.json", metrics)
    tables.sort(key=lambda r: suite.scenarios.index(r["scenario"]))
    table = markdown_table(tables)
    atomic_write_text(out / "suite.md", table)
    if fig is not None:
        write_fig8(fig, out, label=policies["pol"].label, dt_s=configs["fused"].auv.dt_s)
    log(table.rstrip("\n"))
    return metrics


def _source_label(source: str, pipe) -> str:
    if source == "truth":
        return "truth"
    how = "" if pipe.predict == "hold" else f", {pipe.predict.replace('_', ' ')}"
    if source == "fused":
        k = "" if not pipe.extra_refresh else f", refresh {pipe.refresh_every}"
        return f"localizer{k}{how}"
    return f"localizer, refresh {source.removeprefix('fused_r')}{how}"


def write_fig8(rollout_scene, out: Path, *, label: str, dt_s: float) -> None:
    """Fig 8 (``trajectory.png``: paths, estimates, estimate error over time) and an episode GIF
    of the fused Table I episode ``(rollout, scene)``."""
    from uwmarl.envs.render import (
        episode_from_rollout,
        fig8_figure,
        png_bytes,
        render_episode,
        save_episode,
    )

    td, scene = rollout_scene
    episode = episode_from_rollout(td)
    title = f"Fig 8: {label} with the trained localizer (Table I)"
    atomic_write_bytes(out / "trajectory.png",
                       png_bytes(fig8_figure(scene, episode, dt_s=dt_s, title=title)))
    save_episode(out / "trajectory.npz", episode, scene, dt_s=dt_s, title=title)
    render_episode(td, scene, gif=out / "trajectory.gif", every=10)
