"""``uwmarl-localize``: train (``mode=train``) or evaluate (``mode=eval checkpoint=PATH``) a
localizer, or plot runs' training curves (``mode=figures runs=DIR``, also ``uwmarl-localize-figures
runs=DIR``). Writes ``metrics.json`` into the run folder and prints the folder last.

``mode``, ``checkpoint`` and ``runs`` are short for ``localizer.mode`` etc.
(``conf/uwmarl_localize.yaml``).
"""

from __future__ import annotations

from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.config import to_object
from uwmarl.utils.device import resolve_device
from uwmarl.utils.errors import ConfigError
from uwmarl.utils.io import atomic_write_json


def _train(loc, plan, seed: int, device) -> dict:
    from uwmarl.localization.experiment import train_from_config

    return train_from_config(loc, plan, seed=seed, out_dir=run_dir(), device=device)


def _eval(loc, plan, seed: int, device) -> dict:
    from uwmarl.localization.experiment import EvalOptions, eval_run

    return eval_run(plan, checkpoint=loc.checkpoint, name=loc.name,
                    evaluation=EvalOptions.from_config(loc),
                    allow_physics_mismatch=loc.allow_physics_mismatch, device=device)


MODES = {"train": _train, "eval": _eval}


def task(cfg: DictConfig) -> None:
    from uwmarl.localization.experiment import DataPlan

    device = resolve_device(cfg.device)
    loc = to_object(cfg.localizer)
    if loc.num_threads > 0:
        import torch

        torch.set_num_threads(loc.num_threads)
    if loc.mode == "figures":
        from uwmarl.localization.figures import plot_runs

        if not loc.runs:
            raise ConfigError("mode=figures needs runs=DIR (a run or multirun folder)")
        atomic_write_json(run_dir() / "metrics.json", plot_runs(loc.runs, run_dir()))
        return
    if loc.mode not in MODES:
        raise ConfigError(f"unknown mode '{loc.mode}'; choose from {sorted([*MODES, 'figures'])}")
    plan = DataPlan.from_config(to_object(cfg.data), to_object(cfg.physics))
    metrics = MODES[loc.mode](loc, plan, int(cfg.seed), device)
    atomic_write_json(run_dir() / "metrics.json", metrics)
    for k, v in metrics.items():
        print(f"{k}: {v:.6g}" if isinstance(v, float) else f"{k}: {v}")


main = cli(task, config_name="uwmarl_localize")
# uwmarl-localize-figures runs=DIR == uwmarl-localize mode=figures runs=DIR
figures_main = cli(task, config_name="uwmarl_localize_figures")

if __name__ == "__main__":
    main()
