"""The training loop: collect with TorchRL's ``Collector``, learn, evaluate, log, checkpoint.

One epoch = ``num_envs * steps_per_epoch`` env frames. Each epoch reseeds the env's generator from
(seed, epoch) and starts fresh episodes, so the state at an epoch boundary is fully described by the
checkpoint (learner, buffer, counters, torch RNG, and the CUDA RNG on a CUDA device) and ``resume``
continues bit-for-bit as an uninterrupted run would on the same device (the env keeps its
simulator state on the object, not in a tensordict, so a mid-episode restart point would need the
env's internals). With ``steps_per_epoch`` equal to the env's ``max_steps`` an epoch holds exactly
one episode per env unless some terminate early. The envs, the collector and the learner run on
the ``device`` given to :func:`train` (resolved once by the entry point).

After every epoch: ``history.json`` (one row per epoch: ``train/...``, ``eval/...``, ``loss/...``,
``time/...``), TensorBoard scalars, and ``checkpoint.pt`` (atomic, checksummed). A non-finite loss
raises :class:`~uwmarl.utils.TrainingDiverged` before anything of that epoch is saved.
"""

from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np
import torch
from torchrl.collectors import Collector

from uwmarl.envs import AUVTrackingEnv
from uwmarl.rl.average import AVERAGED, average_window
from uwmarl.rl.checkpoint import (
    CHECKPOINT,
    check_resumable,
    checkpoint_state,
    load_checkpoint,
    policy_snapshot,
    snapshot_epochs,
    snapshot_path,
    spec_sizes,
)
from uwmarl.rl.evaluate import WARMUP, eval_env_config, seeded_episode_rows
from uwmarl.rl.metrics import EpisodeStats, summarise
from uwmarl.rl.registry import algorithm_spec, build_learner, resolve_n_agents
from uwmarl.utils import ConfigError, TrainingDiverged, atomic_torch_save, atomic_write_json
from uwmarl.utils.device import set_rng_state

BEST = "best.pt"

#: checkpoint selection rules by ``train.select``: in-training evaluation metrics -> score (higher
#: is better). ``safe_track``: the track ratio (any AUV) less one per contact and per site exit,
#: i.e. an episode that ends in a crash counts as if it tracked nothing.
SELECTION = {
    "track": lambda m: m["track_ratio"],
    "safe_track": lambda m: m["track_ratio"] - m["collisions"] - m["exits"],
}


def epoch_seed(seed: int, epoch: int) -> int:
    """Seed of the env's generator in ``epoch`` of run ``seed`` (independent streams)."""
    return int(np.random.SeedSequence([seed, epoch, 0x7EA1]).generate_state(1)[0])


def _flat(prefix: str, d: dict) -> dict[str, float]:
    return {f"{prefix}/{k}": v for k, v in d.items()}


def check_schedule(*, epochs: int, steps_per_epoch: int, steps_per_batch: int) -> None:
    """ConfigError unless the epoch is a whole number of collector batches and epochs >= 1."""
    if steps_per_batch < 1 or steps_per_epoch % steps_per_batch:
        raise ConfigError(
            f"train.steps_per_epoch={steps_per_epoch} must be a positive multiple of "
            f"train.steps_per_batch={steps_per_batch}"
        )
    if epochs < 1:
        raise ConfigError(f"train.epochs={epochs} must be >= 1")


def validate_train(train_cfg) -> None:
    """The checks of a ``train`` node (a ``TrainConfig``) beyond its ranges: the schedule, the
    selection rule and the deployed average (one-line ConfigErrors naming the key)."""
    check_schedule(epochs=train_cfg.epochs, steps_per_epoch=train_cfg.steps_per_epoch,
                   steps_per_batch=train_cfg.steps_per_batch)  # fmt: skip
    check_selection(train_cfg.select, train_cfg.eval_every)
    check_average(train_cfg.average_from, epochs=train_cfg.epochs,
                  snapshot_every=train_cfg.snapshot_every, select=train_cfg.select)


def check_average(average_from: int | None, *, epochs: int, snapshot_every: int,
                  select: str | None) -> None:
    """ConfigError unless ``train.average_from`` is off or averages at least one snapshot of a
    run of ``epochs`` epochs, and no selection rule also picks the deployed policy."""
    if average_from is None:
        return
    key = f"train.average_from={average_from}"
    if select is not None:
        raise ConfigError(f"{key} and train.select={select} both choose the deployed policy: "
                          "set one of them to null")  # fmt: skip
    if not snapshot_every:
        raise ConfigError(f"{key} averages the run's snapshots: set train.snapshot_every=k")
    if not 1 <= average_from <= epochs:
        raise ConfigError(f"{key} must be between 1 and train.epochs={epochs}")
    if epochs // snapshot_every * snapshot_every < average_from:
        raise ConfigError(f"{key}: no snapshot from there to epoch {epochs} "
                          f"(train.snapshot_every={snapshot_every})")


def deployed_file(train_cfg) -> str:
    """The file of a training run that is its policy: ``averaged.pt`` with
    ``train.average_from``, ``best.pt`` with ``train.select``, else ``checkpoint.pt``."""
    if train_cfg.average_from is not None:
        return AVERAGED
    return BEST if train_cfg.select else CHECKPOINT


def set_warmup(learner, env: AUVTrackingEnv, *, name: str, noise: float, algorithm: str,
               action_mode: str) -> None:
    """Give ``learner`` the ``train.warmup_policy`` behaviour of :data:`WARMUP`."""
    if name not in WARMUP:
        raise ConfigError(f"train.warmup_policy={name!r}: use {' or '.join(WARMUP)}")
    make = WARMUP[name]
    if make is None:
        return
    if action_mode == "residual":
        raise ConfigError(f"train.warmup_policy={name} with env.action_mode=residual: the "
                          "residual env already acts as the tracker, use random")  # fmt: skip
    if not algorithm_spec(algorithm).off_policy:
        raise ConfigError(f"train.warmup_policy={name} needs an off-policy algorithm, "
                          f"not {algorithm}")  # fmt: skip
    learner.warmup_policy = make(env, noise)


def resume_from(learner, path, *, algo_dict: dict, env_cfg, n_agents: int, epochs: int,
                device: torch.device | str = "cpu") -> tuple[list[dict], int]:
    """Load checkpoint ``path`` (mapped to ``device``) into ``learner`` and the torch RNG after
    checking that it continues this run; returns (history rows, epochs done)."""
    state = load_checkpoint(path, algorithm=algo_dict["name"], device=device)
    check_resumable(state, path, algo_dict=algo_dict, env_cfg=env_cfg, n_agents=n_agents,
                    epochs=epochs)  # fmt: skip
    learner.load_state_dict(state["learner"])
    set_rng_state(state["rng"], device)
    return list(state["history"]), state["epoch"]


def collect_and_learn(env: AUVTrackingEnv, learner, stats: EpisodeStats, *, frames: int,
                      frames_per_batch: int, epoch: int, ckpt: Path, bar=None) -> dict:
    """One epoch of TorchRL ``Collector`` batches, each stored and learned from; returns the
    epoch's mean losses and its ``time/...`` entries. The collector steps the env on its own
    device (where the learner's networks are). A non-finite loss raises
    :class:`TrainingDiverged` naming the epoch and the last good checkpoint."""
    updates0 = learner.updates
    collector = Collector(env, learner.behaviour, frames_per_batch=frames_per_batch,
                          total_frames=frames, env_device=env.device)  # fmt: skip
    t_collect = t_learn = 0.0
    losses: dict[str, float] = {}
    n_loss = 0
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
    row = {k: v / n_loss for k, v in losses.items()}
    row.update({
        "time/frames_per_s": frames / (t_collect + t_learn),
        "time/updates_per_s": (learner.updates - updates0) / max(t_learn, 1e-9),
        "time/collect_s": t_collect,
        "time/learn_s": t_learn,
    })  # fmt: skip
    return row


def evaluate_epoch(eval_env, learner, *, horizon: int, seed: int, seeds: int = 1, logger,
                   figure: bool) -> dict:
    """Deterministic evaluation episodes from ``seeds`` consecutive seeds from ``seed`` (the
    un-prefixed means of :func:`summarise`); with ``figure``, the first episode goes to
    TensorBoard as an image."""
    rows, rollout = seeded_episode_rows(eval_env, learner.policy, horizon=horizon, seed=seed,
                                        seeds=seeds)  # fmt: skip
    if logger is not None and figure:
        from uwmarl.envs.render import render_episode

        render_episode(rollout, eval_env.scene(), writer=logger.experiment,
                       tag="eval/episode", global_step=learner.frames)  # fmt: skip
    return summarise(rows)


def check_selection(select: str | None, eval_every: int) -> None:
    """ConfigError unless ``select`` is off or a :data:`SELECTION` rule with evaluations on."""
    if select is None:
        return
    if select not in SELECTION:
        raise ConfigError(f"train.select={select!r}: use {' or '.join(SELECTION)} (or null)")
    if not eval_every:
        raise ConfigError(f"train.select={select} scores the in-training evaluations: "
                          "train.eval_every must be > 0")  # fmt: skip


def carry_snapshots(resume, out: Path, upto: int) -> None:
    """Copy the policy snapshots of epochs up to ``upto`` from a resumed checkpoint's run folder
    into ``out`` when that is another folder, so the run folder holds its whole sequence (the
    window ``train.average_from`` averages included)."""
    src = Path(resume).parent
    if src.resolve() == out.resolve():
        return
    for epoch, f in snapshot_epochs(src).items():
        dst = snapshot_path(out, epoch)
        if epoch <= upto and not dst.exists():
            atomic_torch_save(load_checkpoint(f), dst)


def carry_best(history: list[dict], resume, out: Path) -> tuple[float, int]:
    """(best score, its epoch) of a resumed run's history, with that epoch's ``best.pt`` copied
    next to the resumed checkpoint into ``out``; ``(-inf, 0)`` (the next evaluation writes
    ``best.pt``) for a fresh run or when the resumed folder holds no ``best.pt`` of that epoch."""
    scores = [(r["select/score"], -r["epoch"]) for r in history if "select/score" in r]
    if not scores or resume is None:
        return -math.inf, 0
    score, neg_epoch = max(scores)  # the earliest of equal scores, as the loop keeps it
    src, dst = Path(resume).parent / BEST, out / BEST
    if src.is_file() and src.resolve() != dst.resolve():
        state = load_checkpoint(src)
        if state["epoch"] != -neg_epoch:
            return -math.inf, 0
        atomic_torch_save(state, dst)
    elif not src.is_file():
        return -math.inf, 0
    return score, -neg_epoch


def log_row(logger, row: dict, step: int) -> None:
    """Every finite namespaced scalar of a history row to the TorchRL logger."""
    if logger is None:
        return
    for k, v in row.items():
        if "/" in k and isinstance(v, float) and math.isfinite(v):
            logger.log_scalar(k, v, step=step)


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
    eval_seeds: int = 1,
    select: str | None = None,
    snapshot_every: int = 0,
    average_from: int | None = None,
    out_dir: str | Path,
    resume: str | Path | None = None,
    logger=None,
    progress: bool = False,
    device: torch.device | str = "cpu",
) -> dict:
    """Train ``algorithm`` (an ``AlgorithmConfig``) on ``env_cfg`` (an ``EnvConfig`` whose
    ``n_agents`` is already the run's); returns the last history row.

    ``device``: where the envs, the collector, the learner (networks, optimisers, replay
    storage) and the evaluation envs run; episode statistics are summed on the CPU.

    ``logger``: a TorchRL logger (``log_scalar``) or ``None``. Writes ``checkpoint.pt`` and
    ``history.json`` into ``out_dir`` after every epoch.

    ``select``: a :data:`SELECTION` rule; after every in-training evaluation (``eval_seeds``
    batches of ``eval_episodes`` from ``eval_seed``: the training scenario, seeds no training
    epoch uses) the score goes into the row (``select/score``) and, when it beats every earlier
    one, the checkpoint is also written as ``best.pt`` (``select/best_epoch``: its epoch). The
    evaluation draws on the eval env's own generator only, so selection leaves training as it is.

    ``snapshot_every``: every k epochs the policy also goes to ``snapshots/epoch_<k>.pt``
    (:func:`~uwmarl.rl.checkpoint.policy_snapshot`; 0 = never). ``average_from``: at the end,
    the uniform average of the snapshots from that epoch on goes to ``averaged.pt``
    (:func:`~uwmarl.rl.average.average_window`).
    """
    out, ckpt = Path(out_dir), Path(out_dir) / CHECKPOINT
    check_schedule(epochs=epochs, steps_per_epoch=steps_per_epoch, steps_per_batch=steps_per_batch)
    check_selection(select, eval_every)
    check_average(average_from, epochs=epochs, snapshot_every=snapshot_every, select=select)
    if eval_seeds < 1:
        raise ConfigError(f"train.eval_seeds={eval_seeds} must be >= 1")
    device = torch.device(device)
    torch.manual_seed(seed)
    env = AUVTrackingEnv(env_cfg, num_envs=num_envs, seed=epoch_seed(seed, 0), device=device)
    obs_dim, action_spec = spec_sizes(env)
    n = env.n_agents
    learner = build_learner(algorithm, obs_dim=obs_dim, action_spec=action_spec, n_agents=n,
                            device=device)  # fmt: skip
    set_warmup(learner, env, name=warmup_policy, noise=warmup_noise, algorithm=algorithm.name,
               action_mode=env_cfg.action_mode)  # fmt: skip
    # every object is built before a resumed run's RNG state is restored: building one may draw
    # from the global generator (the localizer target source initialises a network before it
    # loads its weights), and a draw after the restore would shift every later epoch
    eval_env = None
    if eval_every:
        eval_env = AUVTrackingEnv(eval_env_config(env_cfg, n_agents=n,
                                                  action_mode=env_cfg.action_mode),
                                  num_envs=eval_episodes, seed=eval_seed,
                                  device=device)  # fmt: skip
    algo_dict, env_dict = dataclasses.asdict(algorithm), dataclasses.asdict(env_cfg)
    history: list[dict] = []
    start = 0
    if resume is not None:
        history, start = resume_from(learner, resume, algo_dict=algo_dict, env_cfg=env_cfg,
                                     n_agents=n, epochs=epochs, device=device)  # fmt: skip
    best_score, best_epoch = carry_best(history, resume, out) if select else (-math.inf, 0)
    if resume is not None and snapshot_every:
        carry_snapshots(resume, out, start)
    frames_per_epoch = num_envs * steps_per_epoch
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=epochs * frames_per_epoch, initial=start * frames_per_epoch,
                   unit="frame", dynamic_ncols=True)  # fmt: skip
    row: dict = {}
    for epoch in range(start, epochs):
        env.set_seed(epoch_seed(seed, epoch))
        stats = EpisodeStats(num_envs, n, target_distance_m=env_cfg.target_distance_m,
                             radius_m=env_cfg.auv.radius_m, dt_s=env_cfg.auv.dt_s)  # fmt: skip
        timed = collect_and_learn(env, learner, stats, frames=frames_per_epoch,
                                  frames_per_batch=num_envs * steps_per_batch, epoch=epoch,
                                  ckpt=ckpt, bar=bar)  # fmt: skip
        stats.close_all()
        row = {"epoch": epoch + 1, "frames": learner.frames, "updates": learner.updates,
               **_flat("train", summarise(stats.rows)), **timed}  # fmt: skip
        last = epoch + 1 == epochs
        if eval_env is not None and ((epoch + 1) % eval_every == 0 or last):
            figure = bool(figure_every) and ((epoch + 1) % figure_every == 0 or last)
            metrics = evaluate_epoch(eval_env, learner, seed=eval_seed, seeds=eval_seeds,
                                     horizon=eval_horizon or env_cfg.max_steps, logger=logger,
                                     figure=figure)  # fmt: skip
            row.update(_flat("eval", metrics))
            if select is not None:
                row["select/score"] = SELECTION[select](metrics)
        improved = row.get("select/score", -math.inf) > best_score
        if improved:
            best_score, best_epoch = row["select/score"], epoch + 1
        if select is not None:
            row["select/best_epoch"] = best_epoch
        history.append(row)
        state = checkpoint_state(learner, algorithm=algo_dict, env=env_dict, epoch=epoch + 1,
                                 history=history, device=device)  # fmt: skip
        atomic_torch_save(state, ckpt)
        if improved:
            atomic_torch_save(state, out / BEST)
        if snapshot_every and (epoch + 1) % snapshot_every == 0:
            atomic_torch_save(policy_snapshot(state), snapshot_path(out, epoch + 1))
        atomic_write_json(out / "history.json", history)
        log_row(logger, row, learner.frames)
        if bar is not None:
            bar.set_postfix(epoch=epoch + 1, reward=f"{row.get('train/team_reward', math.nan):.3g}",
                            fps=f"{row['time/frames_per_s']:.0f}")  # fmt: skip
    if bar is not None:
        bar.close()
    if average_from is not None:  # a resumed run's earlier snapshots are in the window too
        atomic_torch_save(average_window(out, average_from, epochs), out / AVERAGED)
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
              resume=None, device: torch.device | str = "cpu") -> dict:
    """A logged training run in ``out_dir`` on ``device``, as ``uwmarl-train`` and the pipeline's
    policy stage make it: ``run.json`` (algorithm, seed, flat hyper-parameters), TensorBoard under
    ``tb/``, ``checkpoint.pt`` / ``history.json`` after every epoch, ``metrics.json`` at the end.
    Returns the metrics (the last history row)."""
    from torchrl.record.loggers import TensorboardLogger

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
    try:
        row = train(algorithm=algorithm, env_cfg=env_cfg, seed=int(seed), out_dir=out,
                    resume=resume, logger=logger, device=device,
                    **loop_arguments(train_cfg, eval_cfg))  # fmt: skip
    finally:  # the event files are complete when the run returns (or fails)
        logger.experiment.close()
    metrics = {"algorithm": algorithm.name, "seed": int(seed), "deployed": deployed_file(train_cfg),
               **row}  # fmt: skip
    atomic_write_json(out / "metrics.json", metrics)
    return metrics


def loop_arguments(train_cfg, eval_cfg) -> dict:
    """The keyword arguments of :func:`train` that the ``train`` and ``eval`` config nodes set:
    the one mapping from those configs to the loop."""
    return dict(
        epochs=train_cfg.epochs, num_envs=train_cfg.num_envs,
        steps_per_epoch=train_cfg.steps_per_epoch, steps_per_batch=train_cfg.steps_per_batch,
        eval_every=train_cfg.eval_every, eval_episodes=eval_cfg.episodes, eval_seed=eval_cfg.seed,
        eval_horizon=eval_cfg.max_steps, figure_every=train_cfg.figure_every,
        warmup_policy=train_cfg.warmup_policy, warmup_noise=train_cfg.warmup_noise,
        eval_seeds=train_cfg.eval_seeds, select=train_cfg.select, progress=train_cfg.progress,
        snapshot_every=train_cfg.snapshot_every, average_from=train_cfg.average_from,
    )  # fmt: skip
