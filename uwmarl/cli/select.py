"""``uwmarl-select``: checkpoint selection again, after training, on more validation episodes.

    uwmarl-select run=outputs/train/<time>                          # the run's own validation
    uwmarl-select run=outputs/train/<time> eval.episodes=64 eval.seeds=2 first_epoch=100
    uwmarl-select run=outputs/train/<time> validation=suite     # suite scenarios, own streams

Every ``snapshots/epoch_<k>.pt`` of the run (``train.snapshot_every=k``) runs ``eval.episodes``
parallel episodes per seed for ``eval.seeds`` seeds from ``eval.seed`` on the run's own training
scenario without respawns, and is scored by the ``select`` rule (the run's ``train.select`` if
not given); see :mod:`uwmarl.rl.reselect`. The run folder is left as it is; this command's own
folder gets ``selection.md`` (one row per snapshot, with the in-training score where there is
one), ``selection.json``, ``metrics.json`` and ``best.pt`` (the best snapshot, for
``uwmarl-eval suite=default checkpoint=<folder>/best.pt``).

``validation=suite`` scores the snapshots on the ``suite`` scenarios instead (default
``conf/suite/validation.yaml``: random starts, the evasive target and other obstacle layouts on
suite seed 60000, none of the reported suite's streams) with the ``env`` base config, as
``uwmarl-eval suite=...`` runs them.
"""

from __future__ import annotations

import torch
from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.config import to_object
from uwmarl.rl.reselect import make_validation, reselect
from uwmarl.utils import ConfigError
from uwmarl.utils.device import resolve_device


def task(cfg: DictConfig) -> None:
    if not cfg.get("run"):
        raise ConfigError("run= is required: the PATH of a training run folder with snapshots/")
    device = resolve_device(cfg.device)
    torch.set_num_threads(int(cfg.train.threads))
    validation = make_validation(str(cfg.validation), to_object(cfg.eval), to_object(cfg.suite),
                                 to_object(cfg.env))  # fmt: skip
    m = reselect(str(cfg.run), run_dir(), validation, rule=cfg.get("select"),
                 first_epoch=int(cfg.first_epoch), device=device)  # fmt: skip
    print(f"best: epoch {m['best_epoch']} of {m['snapshots']} snapshots, {m['select']} score "
          f"{m['best_score']:.3f} over {m['episodes']} {m['validation']} episodes")


main = cli(task, config_name="uwmarl_select")

if __name__ == "__main__":
    main()
