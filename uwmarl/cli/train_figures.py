"""``uwmarl-train-figures``: Figs 6-7 and the results summary from training run folders.

    uwmarl-train -m algorithm=masac,isac,sac,ppo seed=0,1,2
    uwmarl-train-figures runs=outputs/multirun/train/<time>

Writes ``fig6_reward_curves.png``, ``fig7_last_epochs.png``, ``eval_vs_wall_time.png`` (the
in-training evaluation of every run against its training wall time) and ``summary.json`` (per
algorithm: last-epoch ``eval/`` and ``train/`` means with 95 % CIs over seeds, Fig 7's
statistics for the team and the per-AUV reward, the first algorithm's last-epochs mean minus
each other's with its Welch 95 % CI over seeds, and the epoch at which each seed first reaches
90 % of its final reward).

With ``suites=[<folder>,...]`` (``uwmarl-eval suite=... checkpoints=[...]`` output folders whose
checkpoints are epochs of training runs: snapshots, ``best.pt``, ``checkpoint.pt``) it also writes
``suite_vs_wall_time.png`` and ``suite_budget.json``: every checkpoint's suite rows against the
epochs, frames, updates and training wall time behind it (:mod:`uwmarl.rl.budget`). With
``reference=<folder>`` (``uwmarl-eval suite=... policy=heuristic``) the figure marks that
policy's track ratio and the floor ``reference - floor_margin``, and the JSON says per checkpoint
whether every scenario meets the floor with at most ``max_contacts`` contacts per episode:

    uwmarl-train-figures runs=<runs> "suites=[<suite of the snapshots>]" reference=<heuristic suite>

``epochs=N`` draws every run over its first ``N`` epochs (one budget for runs trained to
different lengths; a run with fewer epochs is an error naming it).
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.rl.budget import budget_rows, floors_met, reference_values, suite_vs_wall_time
from uwmarl.rl.figures import (
    convergence_epochs,
    eval_vs_wall_time,
    fig6,
    fig7,
    last_epochs,
    last_epochs_differences,
    load_runs,
    png_bytes,
    positive_epochs,
    summary,
)
from uwmarl.utils import ConfigError
from uwmarl.utils.io import atomic_write_bytes, atomic_write_json


def task(cfg: DictConfig) -> None:
    if not cfg.runs or not Path(str(cfg.runs)).is_dir():
        raise ConfigError(f"runs={cfg.runs} is not a folder of training runs")
    epochs = None if cfg.epochs is None else positive_epochs("epochs", cfg.epochs)
    last = positive_epochs("last_epochs", cfg.last_epochs)
    runs = load_runs(str(cfg.runs), epochs=epochs)
    if epochs is not None and last > epochs:
        raise ConfigError(f"last_epochs={last}: longer than the runs drawn (epochs={epochs})")
    if not runs:
        raise ConfigError(f"runs={cfg.runs} holds no training run (run.json + history.json)")
    out = run_dir()
    atomic_write_bytes(out / "fig6_reward_curves.png", png_bytes(fig6(runs)))
    atomic_write_bytes(out / "fig7_last_epochs.png", png_bytes(fig7(runs, last=last)))
    atomic_write_bytes(out / "eval_vs_wall_time.png", png_bytes(eval_vs_wall_time(runs)))
    atomic_write_json(out / "summary.json", {
        "final": summary(runs),
        "last_epochs": last_epochs(runs, last=last),
        "last_epochs_per_auv": last_epochs(runs, last=last, key="train/agent_reward"),
        "convergence_epoch": convergence_epochs(runs),
        "last_epochs_differences": last_epochs_differences(runs, last=last),
        "last_epochs_differences_per_auv": last_epochs_differences(runs, last=last,
                                                                   key="train/agent_reward"),
    })  # fmt: skip
    for algo, rows in runs.items():
        print(f"{algo}: {len(rows)} runs, {min(len(h) for h in rows)} epochs")
    if cfg.suites:
        budget(list(cfg.suites), cfg, out)


def budget(suites: list, cfg: DictConfig, out: Path) -> None:
    """``suite_vs_wall_time.png`` and ``suite_budget.json`` from the ``suites`` folders."""
    rows = budget_rows(suites)
    ref = reference_values(cfg.reference) if cfg.reference else None
    margin = float(cfg.floor_margin)
    atomic_write_bytes(out / "suite_vs_wall_time.png",
                       png_bytes(suite_vs_wall_time(rows, ref, margin=margin)))
    floors = (floors_met(rows, ref, margin=margin, max_contacts=float(cfg.max_contacts))
              if ref else [])  # fmt: skip
    atomic_write_json(out / "suite_budget.json", {"rows": rows, "reference": ref,
                                                  "floors": floors})  # fmt: skip
    for f in floors:
        verdict = "floors met" if f["met"] else "missed: " + ", ".join(f["missed"])
        print(f"{f['checkpoint']}: epoch {f['epoch']}, {f['wall_min']:.1f} min, {verdict}")


main = cli(task, config_name="uwmarl_train_figures")

if __name__ == "__main__":
    main()
