"""Small builders shared by the tests: envs, composed configs, tiny trainings, tiny sites.

Import them (``from tests.helpers import make``); the fixtures that wrap some of them live in
``tests/conftest.py``.
"""

from __future__ import annotations

import dataclasses
import sys
from dataclasses import replace
from pathlib import Path

import torch
from hydra import compose as hydra_compose
from hydra import initialize_config_dir

from uwmarl.cli._hydra import CONF_DIR
from uwmarl.config import register_all, to_object
from uwmarl.envs import AUVTrackingEnv, EnvConfig
from uwmarl.envs.config import TargetConfig
from uwmarl.localization.config import LocalizerConfig
from uwmarl.localization.dataset import DatasetSpec
from uwmarl.localization.experiment import DataPlan, EvalOptions, train_run
from uwmarl.localization.models import model_kwargs
from uwmarl.rl.registry import resolve_n_agents

CONF = Path(CONF_DIR)
RECIPES = sorted(f.stem for f in (CONF / "recipe").glob("*.yaml"))  # conf/recipe/ options

# --- envs ---------------------------------------------------------------------------------------


def make(num_envs: int = 2, seed: int = 0, **overrides) -> AUVTrackingEnv:
    """An env from the default (Table I) config with top-level overrides."""
    return AUVTrackingEnv(replace(EnvConfig(), **overrides), num_envs=num_envs, seed=seed)


def train_cfg(**overrides) -> EnvConfig:
    """Training mode: random starts, random-waypoint target, capture respawn."""
    base = dict(
        random_start=True, capture_reset=True, target=TargetConfig(motion="random_waypoints")
    )
    base.update(overrides)
    return replace(EnvConfig(), **base)


class Const:
    """A policy that always writes the same ``("agents", "action")``."""

    def __init__(self, action) -> None:
        self.action = action

    def __call__(self, td):
        return td.set(
            ("agents", "action"), self.action.expand(*td.batch_size, *self.action.shape[-2:])
        )


def tensors_equal(a: dict, b: dict) -> bool:
    """Two dicts of tensors with the same keys and bit-identical values."""
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


# --- configs and trainings ----------------------------------------------------------------------


def compose(*overrides: str, config: str = "uwmarl_train", profile: str | None = "quick",
            hydra: bool = False):
    """The composed root ``config`` with ``profile=<profile>`` (none if None) and ``overrides``;
    ``hydra=True`` keeps the ``hydra`` node (sweeper params)."""
    register_all()
    head = [f"profile={profile}"] if profile else []
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return hydra_compose(config_name=config, overrides=[*head, *overrides],
                             return_hydra_config=hydra)  # fmt: skip


def train_kwargs(cfg, out_dir, **extra) -> dict:
    """Keyword arguments of :func:`uwmarl.rl.train.train` from a composed config (the loop's own
    mapping, :func:`uwmarl.rl.train.loop_arguments`; no figures, no progress bar)."""
    from uwmarl.rl.train import loop_arguments

    algo, env = to_object(cfg.algorithm), to_object(cfg.env)
    env = dataclasses.replace(env, n_agents=resolve_n_agents(algo.name, algo.n_agents,
                                                             env.n_agents))
    kw = dict(algorithm=algo, env_cfg=env, seed=int(cfg.seed), out_dir=out_dir,
              **loop_arguments(to_object(cfg.train), to_object(cfg.eval)))
    kw.update(figure_every=0, progress=False, **extra)
    return kw


def run_main(monkeypatch, capsys, main, *args: str) -> tuple[int, str, str]:
    """Run a console-script ``main`` in-process with ``args``: (exit code, stdout, stderr)."""
    monkeypatch.setattr(sys, "argv", ["prog", *args])
    code = 0
    try:
        main()
    except SystemExit as exc:
        code = int(exc.code or 0)
    out = capsys.readouterr()
    return code, out.out, out.err


# --- tiny localization sites --------------------------------------------------------------------


def tiny_spec(**overrides) -> DatasetSpec:
    """A 400 m x 400 m site, 100 m cells (16 classes), one line of 8 sensors in 50 m of water."""
    base = dict(
        site_m=(-200.0, 200.0, -200.0, 200.0),
        cell_m=100.0,
        n_lines=1,
        sensors_per_line=8,
        line_y_m=None,
        sampling="uniform",
        freq_hz=5.0,
        depth_m=(0.0, 50.0),
        conductivity_s_per_m=(1e-8, 3.33, 1.0),
        source_depth_m=5.0,
        moment_am=1.0,
        heading_rad=0.0,
    )
    return DatasetSpec(**(base | overrides))


def tiny_plan(cache_dir, **overrides) -> DataPlan:
    """A :class:`DataPlan` on :func:`tiny_spec` (spec keys and plan keys both accepted)."""
    spec_keys = set(DatasetSpec.__dataclass_fields__)
    spec = tiny_spec(**{k: v for k, v in overrides.items() if k in spec_keys})
    base = dict(
        n_train=1500, n_val=300, n_test=300, seed=0, noise_eta=0.1, noise_floor_v_per_m=0.0,
        representation="logamp_phase", resample_noise=True,
        cache_dir=None if cache_dir is None else str(cache_dir),
    )
    rest = {k: v for k, v in overrides.items() if k not in spec_keys}
    return DataPlan(spec=spec, **(base | rest))


#: small versions of every registered localizer (fast on two cores)
SMALL_LOCALIZERS = {
    "cnn": LocalizerConfig(name="cnn", channels=[16, 16, 32, 32, 32], hidden=[64]),
    "elman": LocalizerConfig(name="elman", rnn_hidden=64, hidden=[64]),
    "bp": LocalizerConfig(name="bp", hidden=[64, 64], activation="tanh"),
}


def train_small_localizer(plan, name, out_dir, epochs=12) -> dict:
    """:func:`uwmarl.localization.experiment.train_run` of ``SMALL_LOCALIZERS[name]``: metrics."""
    cfg = SMALL_LOCALIZERS[name]
    return train_run(
        plan, name=name, model_kwargs=model_kwargs(name, cfg), epochs=epochs, batch_size=64,
        lr=3e-3, adam_eps=1e-8, lr_schedule="cosine", weight_decay=0.0,
        evaluation=EvalOptions(eval_batch_size=512, n_inversion=5, n_crlb=20), seed=0,
        out_dir=out_dir, progress=False,
    )
