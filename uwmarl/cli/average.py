"""``uwmarl-average``: the uniform weight average of a run's policy snapshots.

    uwmarl-average run=outputs/train/<time> first_epoch=150     # epochs 150, 175, 200, ...
    uwmarl-average run=outputs/train/<time> first_epoch=100 last_epoch=150

Every ``snapshots/epoch_<k>.pt`` of the run (``train.snapshot_every=k``) from ``first_epoch`` to
``last_epoch`` is averaged weight by weight (:mod:`uwmarl.rl.average`); this command's folder gets
``averaged.pt`` (a policy snapshot: ``uwmarl-eval suite=default checkpoint=<folder>/averaged.pt``)
and ``metrics.json``. The run folder is left as it is.
"""

from __future__ import annotations

from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.rl.average import AVERAGED, average_run
from uwmarl.utils import ConfigError


def task(cfg: DictConfig) -> None:
    if not cfg.get("run"):
        raise ConfigError("run= is required: the PATH of a training run folder with snapshots/")
    last = cfg.get("last_epoch")
    m = average_run(str(cfg.run), run_dir(), first_epoch=int(cfg.first_epoch),
                    last_epoch=None if last is None else int(last))  # fmt: skip
    print(f"averaged {m['snapshots']} snapshots (epochs {m['first_epoch']}-{m['last_epoch']}) "
          f"into {run_dir() / AVERAGED}")


main = cli(task, config_name="uwmarl_average")

if __name__ == "__main__":
    main()
