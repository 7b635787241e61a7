"""``uwmarl-train``: train MASAC, ISAC, SAC or PPO on the tracking env.

    uwmarl-train                                       # MASAC, Table I settings, env=paper
    uwmarl-train algorithm=sac seed=1 env.random_start=true
    uwmarl-train -m algorithm=masac,isac,sac,ppo seed=0,1,2
    uwmarl-train resume=outputs/train/<time>/checkpoint.pt train.epochs=200

The run folder gets ``run.json`` (algorithm, seed, flat hyper-parameters), ``checkpoint.pt``
(+ ``.sha256``), ``history.json``, ``metrics.json`` (the last epoch's row) and ``tb/``
(TensorBoard: ``train/``, ``eval/``, ``loss/``, ``time/``, hparams).
"""

from __future__ import annotations

import dataclasses

import torch
from omegaconf import DictConfig

from uwmarl.cli._hydra import cli, run_dir
from uwmarl.config import to_object
from uwmarl.rl.registry import resolve_n_agents
from uwmarl.rl.train import train_from_config
from uwmarl.utils import ConfigError
from uwmarl.utils.io import atomic_write_json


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


def task(cfg: DictConfig) -> None:
    algo = to_object(cfg.algorithm)
    env_cfg = to_object(cfg.env)
    tcfg, ecfg = to_object(cfg.train), to_object(cfg.eval)
    n = resolve_n_agents(algo.name, algo.n_agents, env_cfg.n_agents)
    env_cfg = dataclasses.replace(env_cfg, n_agents=n)
    torch.set_num_threads(tcfg.threads)
    out = run_dir()
    from torchrl.record.loggers import TensorboardLogger

    logger = TensorboardLogger(exp_name="tb", log_dir=str(out))
    hp = _flat_hparams({"algorithm": dataclasses.asdict(algo), "train": dataclasses.asdict(tcfg),
                        "env": dataclasses.asdict(env_cfg), "seed": int(cfg.seed)})  # fmt: skip
    logger.log_hparams(hp)
    atomic_write_json(out / "run.json", {"algorithm": algo.name, "seed": int(cfg.seed),
                                         "resume": cfg.resume, "hparams": hp})
    if cfg.resume is not None and not str(cfg.resume).strip():
        raise ConfigError("resume= is empty; give the PATH of a checkpoint.pt")
    row = train_from_config(algo, env_cfg, tcfg, ecfg, seed=int(cfg.seed), out_dir=out,
                            resume=cfg.resume, logger=logger)
    atomic_write_json(out / "metrics.json", {"algorithm": algo.name, "seed": int(cfg.seed), **row})
    print(f"{algo.name}: {row['epoch']} epochs, {row['frames']} frames, {row['updates']} updates; "
          f"train team reward {row.get('train/team_reward', float('nan')):.4g}, "
          f"eval track ratio {row.get('eval/track_ratio', float('nan')):.3f}")  # fmt: skip


main = cli(task, config_name="uwmarl_train")

if __name__ == "__main__":
    main()
