"""The training loop: collect with TorchRL's ``Collector``, learn, evaluate, log, checkpoint.

One epoch = ``num_envs * steps_per_epoch`` env frames. Each epoch reseeds the env's generator from
(seed, epoch) and starts fresh episodes, so the state at an epoch boundary is fully described by the
checkpoint (learner, buffer, counters, torch RNG) and ``resume`` continues bit-for-bit as an
uninterrupted run would (the env keeps its simulator state on the object, not in a tensordict, so
a mid-episode restart point would need the env's internals). With ``steps_per_epoch`` equal to
the env's ``max_steps`` an epoch holds exactly one episode per env unless some terminate early.

After every epoch: ``history.json`` (one row per epoch: ``train/...``, ``eval/...``, ``loss/...``,
``time/...``), TensorBoard scalars, and ``checkpoint.pt`` (atomic, checksummed). A non-finite loss
raises :class:`~uwmarl.rl.registry.TrainingDiverged` before anything of that epoch is saved.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np
import torch
from torchrl.collectors import Collector

from uwmarl.envs import AUVTrackingEnv, HeuristicTracker
from uwmarl.rl.evaluate import NoisyPolicy, eval_env_config, run_episodes
from uwmarl.rl.metrics import EpisodeStats, summarise
from uwmarl.rl.registry import TrainingDiverged, build_learner
from uwmarl.utils import ConfigError, atomic_torch_save, atomic_write_json
from uwmarl.utils.io import load_artifact, stamp

CHECKPOINT = "checkpoint.pt"
KIND = "uwmarl.training-checkpoint"


def epoch_seed(seed: int, epoch: int) -> int:
    """Seed of the env's generator in ``epoch`` of run ``seed`` (independent streams)."""
    return int(np.random.SeedSequence([seed, epoch, 0x7EA1]).generate_state(1)[0])


def spec_sizes(env: AUVTrackingEnv) -> tuple[int, object]:
    """(D_obs, unbatched ``("agents", "action")`` spec) of an env: what sizes the networks."""
    obs_dim = env.full_observation_spec_unbatched["agents", "observation"].shape[-1]
    return obs_dim, env.full_action_spec_unbatched["agents", "action"]


def _flat(prefix: str, d: dict) -> dict[str, float]:
    return {f"{prefix}/{k}": v for k, v in d.items()}


def _state_of(learner, *, algorithm: dict, env: dict, epoch: int, history: list) -> dict:
    return stamp({
        "algorithm": algorithm,
        "env": env,
        "epoch": epoch,
        "learner": learner.state_dict(),
        "rng": {"torch": torch.get_rng_state()},
        "history": history,
    }, KIND)


def load_checkpoint(path: str | Path, *, algorithm: str | None = None) -> dict:
    """A verified checkpoint; ConfigError (naming the file) if missing, corrupt or of another
    algorithm than ``algorithm``."""
    state = load_artifact(path, KIND)
    if algorithm is not None and state["algorithm"]["name"] != algorithm:
        raise ConfigError(
            f"checkpoint {path} was trained with algorithm={state['algorithm']['name']}, "
            f"not {algorithm}"
        )
    return state


def trained_action_space(state: dict) -> tuple[str, float | None]:
    """A checkpoint's ``(env.action_mode, env.residual_scale)``; checkpoints written before the
    residual mode existed acted directly."""
    env = state["env"]
    return env.get("action_mode", "direct"), env.get("residual_scale")


def train(
    *,
    algorithm,
    env_cfg,
    epochs: int,
    num_envs: int,
    steps_per_epoch: int,
    steps_per_batch: int,
    eval_every: int,
    eval_episodes: int,
    eval_seed: int,
    eval_horizon: int | None,
    figure_every: int,
    seed: int,
    warmup_policy: str = "random",
    warmup_noise: float = 0.3,
    out_dir: str | Path,
    resume: str | Path | None = None,
    logger=None,
    progress: bool = False,
) -> dict:
    """Train ``algorithm`` (an ``AlgorithmConfig``) on ``env_cfg`` (an ``EnvConfig`` whose
    ``n_agents`` is already the run's); returns the last history row.

    ``logger``: a TorchRL logger (``log_scalar``) or ``None``. Writes ``checkpoint.pt`` and
    ``history.json`` into ``out_dir`` after every epoch.
    """
    out = Path(out_dir)
    if steps_per_batch < 1 or steps_per_epoch % steps_per_batch:
        raise ConfigError(
            f"train.steps_per_epoch={steps_per_epoch} must be a positive multiple of "
            f"train.steps_per_batch={steps_per_batch}"
        )
    if epochs < 1:
        raise ConfigError(f"train.epochs={epochs} must be >= 1")
    torch.manual_seed(seed)
    env = AUVTrackingEnv(env_cfg, num_envs=num_envs, seed=epoch_seed(seed, 0))
    obs_dim, action_spec = spec_sizes(env)
    n = env.n_agents
    learner = build_learner(algorithm, obs_dim=obs_dim, action_spec=action_spec, n_agents=n)
    if warmup_policy == "heuristic":
        if env_cfg.action_mode == "residual":
            raise ConfigError("train.warmup_policy=heuristic with env.action_mode=residual: the "
                              "residual env already acts as the tracker, use random")
        if not hasattr(learner, "warmup_policy"):
            raise ConfigError(f"train.warmup_policy=heuristic needs an off-policy algorithm, "
                              f"not {algorithm.name}")  # fmt: skip
        learner.warmup_policy = NoisyPolicy(HeuristicTracker(env), warmup_noise)
    elif warmup_policy != "random":
        raise ConfigError(f"train.warmup_policy={warmup_policy!r}: use random or heuristic")
    algo_dict, env_dict = dataclasses.asdict(algorithm), dataclasses.asdict(env_cfg)
    history: list[dict] = []
    start = 0
    if resume is not None:
        state = load_checkpoint(resume, algorithm=algorithm.name)
        if state["env"]["n_agents"] != n or state["algorithm"] != algo_dict:
            diff = sorted(k for k in algo_dict if state["algorithm"].get(k) != algo_dict[k])
            raise ConfigError(f"checkpoint {resume} does not match this run "
                              f"(algorithm keys differ: {diff or ['n_agents']})")  # fmt: skip
        for key, have in (("obstacles_m", len(env_cfg.obstacles_m)),
                          ("obs_near_m", env_cfg.obs_near_m)):  # the observation layout
            was = state["env"].get(key, 0.0 if key == "obs_near_m" else None)
            was = len(was) if key == "obstacles_m" else was
            if was != have:
                raise ConfigError(f"checkpoint {resume} was trained with env.{key} giving "
                                  f"{was}, this run has {have}")  # fmt: skip
        trained_mode, _ = trained_action_space(state)
        if trained_mode != env_cfg.action_mode:
            raise ConfigError(f"checkpoint {resume} was trained with env.action_mode="
                              f"{trained_mode}, this run has {env_cfg.action_mode}")  # fmt: skip
        learner.load_state_dict(state["learner"])
        torch.set_rng_state(state["rng"]["torch"])
        history, start = list(state["history"]), state["epoch"]
        if start >= epochs:
            raise ConfigError(f"checkpoint {resume} already holds {start} epochs "
                              f"(train.epochs={epochs}); raise train.epochs")  # fmt: skip
    eval_cfg = eval_env_config(env_cfg, n_agents=n, action_mode=env_cfg.action_mode)
    eval_env = AUVTrackingEnv(eval_cfg, num_envs=eval_episodes,
                              seed=eval_seed) if eval_every else None  # fmt: skip
    horizon = eval_horizon or env_cfg.max_steps
    frames_per_epoch = num_envs * steps_per_epoch
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=epochs * frames_per_epoch, initial=start * frames_per_epoch,
                   unit="frame", dynamic_ncols=True)  # fmt: skip
    ckpt = out / CHECKPOINT
    row: dict = {}
    for epoch in range(start, epochs):
        env.set_seed(epoch_seed(seed, epoch))
        stats = EpisodeStats(num_envs, n, target_distance_m=env_cfg.target_distance_m,
                             radius_m=env_cfg.auv.radius_m, dt_s=env_cfg.auv.dt_s)  # fmt: skip
        collector = Collector(env, learner.behaviour, frames_per_batch=num_envs * steps_per_batch,
                              total_frames=frames_per_epoch)  # fmt: skip
        t_collect = t_learn = 0.0
        losses: dict[str, float] = {}
        n_loss = 0
        updates0 = learner.updates
        t0 = time.perf_counter()
        try:
            for batch in collector:
                t1 = time.perf_counter()
                t_collect += t1 - t0
                stats.add_batch(batch)
                try:
                    logs = learner.observe(batch)
                except TrainingDiverged as exc:
                    kept = f"last good checkpoint: {ckpt}" if ckpt.is_file() else "no checkpoint"
                    raise TrainingDiverged(f"{exc} in epoch {epoch + 1}; training stopped, "
                                           f"{kept}") from None  # fmt: skip
                if logs:
                    n_loss += 1
                    for k, v in logs.items():
                        losses[k] = losses.get(k, 0.0) + v
                t0 = time.perf_counter()
                t_learn += t0 - t1
                if bar is not None:
                    bar.update(batch.numel())
        finally:
            collector.shutdown(close_env=False)
        stats.close_all()
        row = {"epoch": epoch + 1, "frames": learner.frames, "updates": learner.updates}
        row.update(_flat("train", summarise(stats.rows)))
        row.update({k: v / n_loss for k, v in losses.items()})
        wall = t_collect + t_learn
        row.update({
            "time/frames_per_s": frames_per_epoch / wall,
            "time/updates_per_s": (learner.updates - updates0) / max(t_learn, 1e-9),
            "time/collect_s": t_collect,
            "time/learn_s": t_learn,
        })  # fmt: skip
        last = epoch + 1 == epochs
        if eval_env is not None and ((epoch + 1) % eval_every == 0 or last):
            metrics, rollout = run_episodes(eval_env, learner.actor, horizon=horizon,
                                            seed=eval_seed)  # fmt: skip
            row.update(_flat("eval", metrics))
            if logger is not None and figure_every and ((epoch + 1) % figure_every == 0 or last):
                from uwmarl.envs.render import render_episode

                render_episode(rollout, eval_env.scene(), writer=logger.experiment,
                               tag="eval/episode", global_step=learner.frames)  # fmt: skip
        history.append(row)
        atomic_torch_save(_state_of(learner, algorithm=algo_dict, env=env_dict, epoch=epoch + 1,
                                    history=history), ckpt)  # fmt: skip
        atomic_write_json(out / "history.json", history)
        if logger is not None:
            for k, v in row.items():
                if "/" in k and isinstance(v, float) and math.isfinite(v):
                    logger.log_scalar(k, v, step=learner.frames)
        if bar is not None:
            bar.set_postfix(epoch=epoch + 1, reward=f"{row.get('train/team_reward', math.nan):.3g}",
                            fps=f"{row['time/frames_per_s']:.0f}")  # fmt: skip
    if bar is not None:
        bar.close()
    return row


def _flat_hparams(d: dict, prefix: str = "") -> dict:
    """Nested config -> flat {key: scalar} (lists become strings), as TensorBoard's hparams need."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flat_hparams(v, key + "."))
        elif v is None or isinstance(v, (list, tuple)):
            out[key] = str(v)
        else:
            out[key] = v
    return out


def train_run(algorithm, env_cfg, train_cfg, eval_cfg, *, seed: int, out_dir,
              resume=None) -> dict:
    """A logged training run in ``out_dir``, as ``uwmarl-train`` and the pipeline's policy stage
    make it: ``run.json`` (algorithm, seed, flat hyper-parameters), TensorBoard under ``tb/``,
    ``checkpoint.pt`` / ``history.json`` after every epoch, ``metrics.json`` at the end.
    Returns the metrics (the last history row)."""
    from torchrl.record.loggers import TensorboardLogger

    from uwmarl.rl.registry import resolve_n_agents

    out = Path(out_dir)
    if resume is not None and not str(resume).strip():
        raise ConfigError("resume= is empty; give the PATH of a checkpoint.pt")
    n = resolve_n_agents(algorithm.name, algorithm.n_agents, env_cfg.n_agents)
    env_cfg = dataclasses.replace(env_cfg, n_agents=n)
    torch.set_num_threads(train_cfg.threads)
    logger = TensorboardLogger(exp_name="tb", log_dir=str(out))
    hp = _flat_hparams({"algorithm": dataclasses.asdict(algorithm),
                        "train": dataclasses.asdict(train_cfg),
                        "env": dataclasses.asdict(env_cfg), "seed": int(seed)})  # fmt: skip
    logger.log_hparams(hp)
    atomic_write_json(out / "run.json", {"algorithm": algorithm.name, "seed": int(seed),
                                         "resume": resume, "hparams": hp})  # fmt: skip
    row = train_from_config(algorithm, env_cfg, train_cfg, eval_cfg, seed=int(seed),
                            out_dir=out, resume=resume, logger=logger)  # fmt: skip
    metrics = {"algorithm": algorithm.name, "seed": int(seed), **row}
    atomic_write_json(out / "metrics.json", metrics)
    return metrics


def train_from_config(algorithm, env_cfg, train_cfg, eval_cfg, *, seed: int, out_dir, resume=None,
                      logger=None) -> dict:
    """:func:`train` with the ``algorithm`` / ``env`` / ``train`` / ``eval`` config objects (the
    entry points' one mapping from config to arguments); the AUV count is resolved here."""
    from uwmarl.rl.registry import resolve_n_agents

    n = resolve_n_agents(algorithm.name, algorithm.n_agents, env_cfg.n_agents)
    return train(
        algorithm=algorithm, env_cfg=dataclasses.replace(env_cfg, n_agents=n),
        epochs=train_cfg.epochs, num_envs=train_cfg.num_envs,
        steps_per_epoch=train_cfg.steps_per_epoch, steps_per_batch=train_cfg.steps_per_batch,
        eval_every=train_cfg.eval_every, eval_episodes=eval_cfg.episodes, eval_seed=eval_cfg.seed,
        eval_horizon=eval_cfg.max_steps, figure_every=train_cfg.figure_every, seed=seed,
        warmup_policy=train_cfg.warmup_policy, warmup_noise=train_cfg.warmup_noise,
        out_dir=out_dir, resume=resume, logger=logger, progress=train_cfg.progress,
    )  # fmt: skip
