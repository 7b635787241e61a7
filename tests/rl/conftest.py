"""Shared helpers: composed configs (``profile=quick``) and tiny trainings in a temp folder."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from uwmarl.config import register_all, to_object
from uwmarl.rl.registry import resolve_n_agents

CONF = str(Path(__file__).resolve().parents[2] / "conf")


def quick(*overrides: str, config: str = "uwmarl_train"):
    """The composed root config with ``profile=quick`` and ``overrides``."""
    register_all()
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose(config_name=config, overrides=["profile=quick", *overrides])


def train_kwargs(cfg, out_dir, **extra) -> dict:
    """Keyword arguments of :func:`uwmarl.rl.train.train` from a composed config."""
    algo, env = to_object(cfg.algorithm), to_object(cfg.env)
    t, e = to_object(cfg.train), to_object(cfg.eval)
    env = dataclasses.replace(env, n_agents=resolve_n_agents(algo.name, algo.n_agents,
                                                             env.n_agents))
    kw = dict(algorithm=algo, env_cfg=env, epochs=t.epochs, num_envs=t.num_envs,
              steps_per_epoch=t.steps_per_epoch, steps_per_batch=t.steps_per_batch,
              eval_every=t.eval_every, eval_episodes=e.episodes, eval_seed=e.seed,
              eval_horizon=e.max_steps, figure_every=0, seed=int(cfg.seed), out_dir=out_dir,
              warmup_policy=t.warmup_policy, warmup_noise=t.warmup_noise)
    kw.update(extra)
    return kw


def run_main(monkeypatch, capsys, main, *args: str) -> tuple[int, str, str]:
    """Run a console-script ``main`` in-process with ``args``: (exit code, stdout, stderr)."""
    import sys

    monkeypatch.setattr(sys, "argv", ["prog", *args])
    code = 0
    try:
        main()
    except SystemExit as exc:
        code = int(exc.code or 0)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def quick_cfg():
    return quick
