"""``uwmarl-train-figures``: Figs 6-7 and the results summary from training run folders.

    uwmarl-train -m algorithm=masac,isac,sac,ppo seed=0,1,2
    uwmarl-train-figures runs=outputs/multirun/train/<time>

Writes ``fig6_reward_curves.png``, ``fig7_last_epochs.png``, ``eval_vs_wall_time.png`` (the
in-training evaluation of every run against its training wall time) and ``summary.json`` (per
algorithm: last-epoch ``eval/`` and ``train/`` means with 95 % CIs over seeds, Fig 7's
statistics for the team and the per-AUV reward, and the epoch at which each seed first reaches
90 % of its final reward).
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.rl.figures import (
    convergence_epochs,
    eval_vs_wall_time,
    fig6,
    fig7,
    last_epochs,
    load_runs,
    png_bytes,
    summary,
)
from uwmarl.utils import ConfigError
from uwmarl.utils.io import atomic_write_bytes, atomic_write_json


def task(cfg: DictConfig) -> None:
    if not cfg.runs or not Path(str(cfg.runs)).is_dir():
        raise ConfigError(f"runs={cfg.runs} is not a folder of training runs")
    runs = load_runs(str(cfg.runs))
    if not runs:
        raise ConfigError(f"runs={cfg.runs} holds no training run (run.json + history.json)")
    out = run_dir()
    last = int(cfg.last_epochs)
    atomic_write_bytes(out / "fig6_reward_curves.png", png_bytes(fig6(runs)))
    atomic_write_bytes(out / "fig7_last_epochs.png", png_bytes(fig7(runs, last=last)))
    atomic_write_bytes(out / "eval_vs_wall_time.png", png_bytes(eval_vs_wall_time(runs)))
    atomic_write_json(out / "summary.json", {
        "final": summary(runs),
        "last_epochs": last_epochs(runs, last=last),
        "last_epochs_per_auv": last_epochs(runs, last=last, key="train/agent_reward"),
        "convergence_epoch": convergence_epochs(runs),
    })  # fmt: skip
    for algo, rows in runs.items():
        print(f"{algo}: {len(rows)} runs, {min(len(h) for h in rows)} epochs")


main = cli(task, config_name="uwmarl_train_figures")

if __name__ == "__main__":
    main()
