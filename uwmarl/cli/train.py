"""``uwmarl-train``: train MASAC, ISAC, SAC or PPO on the tracking env.

    uwmarl-train                                       # MASAC, Table I settings, env=paper
    uwmarl-train algorithm=sac seed=1 env.random_start=true
    uwmarl-train -m algorithm=masac,isac,sac,ppo seed=0,1,2
    uwmarl-train resume=outputs/train/<time>/checkpoint.pt train.epochs=200
    uwmarl-train device=cuda                           # envs, collector, learner on the GPU

The run folder gets ``run.json`` (algorithm, seed, flat hyper-parameters), ``checkpoint.pt``
(+ ``.sha256``), ``history.json``, ``metrics.json`` (the last epoch's row and ``deployed``: the
file that is the run's policy) and ``tb/`` (TensorBoard: ``train/``, ``eval/``, ``loss/``,
``time/``, hparams); ``snapshots/`` with ``train.snapshot_every``, ``best.pt`` with
``train.select``, ``averaged.pt`` with ``train.average_from``.
"""

from __future__ import annotations

from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.config import to_object
from uwmarl.rl.train import deployed_file, train_run
from uwmarl.utils.device import resolve_device


def task(cfg: DictConfig) -> None:
    device = resolve_device(cfg.device)
    algo, train_cfg = to_object(cfg.algorithm), to_object(cfg.train)
    row = train_run(algo, to_object(cfg.env), train_cfg, to_object(cfg.eval),
                    seed=int(cfg.seed), out_dir=run_dir(), resume=cfg.resume,
                    device=device)  # fmt: skip
    print(f"{algo.name}: {row['epoch']} epochs, {row['frames']} frames, {row['updates']} updates; "
          f"train team reward {row.get('train/team_reward', float('nan')):.4g}, "
          f"eval track ratio {row.get('eval/track_ratio', float('nan')):.3f}; "
          f"deployed policy {run_dir() / deployed_file(train_cfg)}")  # fmt: skip


main = cli(task, config_name="uwmarl_train")

if __name__ == "__main__":
    main()
