"""Weight averaging of a run's policy snapshots after training (``uwmarl-average``).

A training run with ``train.snapshot_every=k`` keeps the policy of every k-th epoch
(``snapshots/epoch_<k>.pt``). The policies of one run late in training lie along one trajectory
of the same networks, and their uniform weight average (stochastic weight averaging, Izmailov et
al. 2018, over snapshots instead of a cyclic schedule) is another policy, often steadier than any
one of them. :func:`average_states` makes it: every floating-point tensor of the learner state
(the deployed policy, the actor and critics) is the mean over the snapshots; counters, the epoch,
the history and the configs are the last snapshot's. The result is a policy snapshot (marked
``snapshot``, so it evaluates like a checkpoint and does not resume) with an ``averaged`` entry
naming its epochs and files.

Nothing is trained again and no evaluation episode decides anything: the epochs averaged are the
user's choice (``first_epoch``, ``last_epoch``). A run with ``train.average_from=k`` writes the
same average of its snapshots from epoch k on as ``averaged.pt`` at its end and deploys it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import torch

from uwmarl.rl.checkpoint import TRAINING_ONLY, load_checkpoint, snapshot_files
from uwmarl.utils import ConfigError
from uwmarl.utils.io import atomic_torch_save, atomic_write_json

#: the averaged snapshot in the command's run folder
AVERAGED = "averaged.pt"


def _mean(values: list, where: str, paths: list) -> object:
    first = values[0]
    if isinstance(first, Mapping):
        for v, p in zip(values[1:], paths[1:]):
            if not isinstance(v, Mapping) or v.keys() != first.keys():
                raise ConfigError(f"{p}: its {where} entries differ from {paths[0]}'s: not the "
                                  f"same networks")  # fmt: skip
        out = {k: _mean([v[k] for v in values], f"{where}.{k}", paths) for k in first}
        return out if type(first) is dict else type(first)(out)  # OrderedDict state dicts
    if isinstance(first, torch.Tensor) and first.is_floating_point():
        for v, p in zip(values[1:], paths[1:]):
            if not isinstance(v, torch.Tensor) or v.shape != first.shape:
                raise ConfigError(f"{p}: {where} has shape {tuple(getattr(v, 'shape', ()))}, "
                                  f"{paths[0]} {tuple(first.shape)}: not the same networks")
        return torch.stack(values).mean(0).to(first.dtype)
    return values[-1]


def average_states(states: list[dict], paths: list) -> dict:
    """The uniform average of policy snapshots (or checkpoints) ``states`` of one training run,
    read from ``paths``: see the module docstring. ConfigError naming the file when a state was
    trained with other settings or holds other networks than the first."""
    if not states:
        raise ConfigError("nothing to average: no snapshot given")
    first = states[0]
    for s, p in zip(states[1:], paths[1:]):
        for key in ("algorithm", "env"):
            if s[key] != first[key]:
                raise ConfigError(f"{p}: trained with other {key} settings than {paths[0]}: "
                                  f"average the snapshots of one run")  # fmt: skip
    # the policy parts of each learner state; _mean checks that they hold the same entries
    parts = [{k: v for k, v in s["learner"].items() if k not in TRAINING_ONLY} for s in states]
    averaged = _mean(parts, "learner", [str(p) for p in paths])
    return {**states[-1], "learner": averaged, "snapshot": True,
            "averaged": {"epochs": [int(s["epoch"]) for s in states],
                         "files": [str(p) for p in paths]}}  # fmt: skip


def average_window(run: str | Path, first_epoch: int = 1,
                   last_epoch: int | None = None) -> dict:
    """The averaged snapshot (:func:`average_states`) of the run's snapshots from ``first_epoch``
    to ``last_epoch`` (every later one if None): what ``uwmarl-average`` writes and what a run
    with ``train.average_from`` deploys."""
    files = snapshot_files(run, first_epoch, last_epoch)
    return average_states([load_checkpoint(f, device="cpu") for f in files], files)


def average_run(run: str | Path, out: str | Path, *, first_epoch: int = 1,
                last_epoch: int | None = None) -> dict:
    """Average the run's snapshots from ``first_epoch`` to ``last_epoch`` into
    ``<out>/averaged.pt``; returns the metrics (``snapshots``, ``first_epoch``, ``last_epoch``).
    Nothing in ``run`` is changed."""
    state = average_window(run, first_epoch, last_epoch)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_torch_save(state, out / AVERAGED)
    epochs = state["averaged"]["epochs"]
    metrics = {"snapshots": len(epochs), "first_epoch": epochs[0], "last_epoch": epochs[-1]}
    atomic_write_json(out / "metrics.json", metrics)
    return metrics
