"""Training checkpoints: what ``checkpoint.pt`` holds, the one writer and the one reader.

A checkpoint (kind ``uwmarl.training-checkpoint``, :mod:`uwmarl.utils.io`) holds the algorithm and
env configs as dicts, the epoch count, the learner's state (networks, targets, alpha, optimisers,
filled replay rows, counters), the torch RNG state (and the CUDA one, trained on CUDA) and the
history rows: everything an exact resume needs. Evaluation reads the env config from it to rebuild
the env the policy was trained in.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import torch

from uwmarl.envs.scene import OBS_LAYOUT_KEYS
from uwmarl.rl.config import AlgorithmConfig
from uwmarl.utils import ConfigError
from uwmarl.utils.device import rng_state
from uwmarl.utils.io import load_artifact, stamp

CHECKPOINT = "checkpoint.pt"
KIND = "uwmarl.training-checkpoint"
ALGORITHM_DEFAULTS = dataclasses.asdict(AlgorithmConfig())
"""Every ``algorithm.*`` key at its schema default: the value of a key a checkpoint predates."""


def spec_sizes(env) -> tuple[int, object]:
    """(D_obs, unbatched ``("agents", "action")`` spec) of an env: what sizes the networks."""
    obs_dim = env.full_observation_spec_unbatched["agents", "observation"].shape[-1]
    return obs_dim, env.full_action_spec_unbatched["agents", "action"]


def checkpoint_state(learner, *, algorithm: dict, env: dict, epoch: int, history: list,
                     device: torch.device | str = "cpu") -> dict:
    """The checkpoint of a run after ``epoch`` epochs (to be written atomically); the RNG state
    of ``device`` (the CUDA generator's too on a CUDA device)."""
    return stamp({
        "algorithm": algorithm,
        "env": env,
        "epoch": epoch,
        "learner": learner.state_dict(),
        "rng": rng_state(device),
        "history": history,
    }, KIND)  # fmt: skip


SNAPSHOTS = "snapshots"
#: the learner entries a policy snapshot leaves out (only resuming reads them)
TRAINING_ONLY = ("optimisers", "buffer")


def snapshot_path(out_dir: str | Path, epoch: int) -> Path:
    """Where the policy snapshot of ``epoch`` goes in a run folder."""
    return Path(out_dir) / SNAPSHOTS / f"epoch_{epoch:04d}.pt"


def snapshot_epochs(run: str | Path) -> dict[int, Path]:
    """{epoch: file} of the run folder's ``snapshots/epoch_<k>.pt``, by epoch (empty if none)."""
    found = {f: re.fullmatch(r"epoch_(\d+)", f.stem) for f in (Path(run) / SNAPSHOTS).glob("*.pt")}
    return dict(sorted((int(m[1]), f) for f, m in found.items() if m))


def snapshot_files(run: str | Path, first_epoch: int = 1,
                   last_epoch: int | None = None) -> list[Path]:
    """The run's ``snapshots/epoch_<k>.pt`` from epoch ``first_epoch`` to ``last_epoch`` (every
    later one if None), by epoch; ConfigError naming the key or the folder for a bad window or
    when there are none."""
    if first_epoch < 1:
        raise ConfigError(f"first_epoch={first_epoch} must be >= 1")
    if last_epoch is not None and last_epoch < first_epoch:
        raise ConfigError(f"last_epoch={last_epoch} is before first_epoch={first_epoch}")
    run = Path(run)
    if not run.is_dir():
        raise ConfigError(f"run={run}: no such run folder")
    last = float("inf") if last_epoch is None else last_epoch
    files = [f for e, f in snapshot_epochs(run).items() if first_epoch <= e <= last]
    if not files:
        window = "on" if last_epoch is None else f"to {last_epoch}"
        raise ConfigError(f"run={run} holds no policy snapshot from epoch {first_epoch} {window} "
                          f"({run / SNAPSHOTS}/epoch_*.pt: train with train.snapshot_every=k)")
    return files


def policy_snapshot(state: dict) -> dict:
    """A checkpoint ``state`` without what only resuming needs (optimisers, replay buffer),
    marked ``snapshot``: evaluation reads it like a checkpoint; :func:`check_resumable` refuses
    it."""
    learner = {k: v for k, v in state["learner"].items() if k not in TRAINING_ONLY}
    return {**state, "learner": learner, "snapshot": True}


def load_checkpoint(path: str | Path, *, algorithm: str | None = None,
                    device: torch.device | str = "cpu") -> dict:
    """A verified checkpoint, its tensors mapped to ``device`` (a checkpoint written on any
    device loads on any other); ConfigError (naming the file) if missing, corrupt or of another
    algorithm than ``algorithm``."""
    state = load_artifact(path, KIND, map_location=device)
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


def check_resumable(state: dict, path, *, algo_dict: dict, env_cfg, n_agents: int,
                    epochs: int) -> None:
    """ConfigError naming the differing setting unless ``state`` (read from ``path``) continues
    this run: same algorithm config and AUV count, same observation layout (obstacle count,
    near-field and team-mate motion blocks), same action mode, and fewer epochs than ``epochs``.
    An algorithm key the checkpoint predates holds its schema default there (a run written
    before the key existed ran with that behaviour)."""
    if state.get("snapshot", False):
        raise ConfigError(f"checkpoint {path} is a policy snapshot (no optimiser or replay "
                          f"state): resume from the run's {CHECKPOINT}")  # fmt: skip
    was = {**ALGORITHM_DEFAULTS, **state["algorithm"]}
    if state["env"]["n_agents"] != n_agents or was != algo_dict:
        diff = sorted(k for k in algo_dict if was.get(k) != algo_dict[k])
        raise ConfigError(f"checkpoint {path} does not match this run "
                          f"(algorithm keys differ: {diff or ['n_agents']})")  # fmt: skip
    layout = {"obstacles_m": (len(env_cfg.obstacles_m), len(state["env"]["obstacles_m"]))}
    for key, default in OBS_LAYOUT_KEYS.items():  # the observation layout
        layout[key] = (getattr(env_cfg, key), state["env"].get(key, default))
    for key, (have, was) in layout.items():
        if was != have:
            raise ConfigError(f"checkpoint {path} was trained with env.{key} giving "
                              f"{was}, this run has {have}")  # fmt: skip
    trained_mode, _ = trained_action_space(state)
    if trained_mode != env_cfg.action_mode:
        raise ConfigError(f"checkpoint {path} was trained with env.action_mode="
                          f"{trained_mode}, this run has {env_cfg.action_mode}")  # fmt: skip
    if state["epoch"] >= epochs:
        raise ConfigError(f"checkpoint {path} already holds {state['epoch']} epochs "
                          f"(train.epochs={epochs}); raise train.epochs")  # fmt: skip
