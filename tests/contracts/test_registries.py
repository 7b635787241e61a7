"""Registries are complete: every registered algorithm trains, every registered localizer
composes, builds and passes gradients, every target motion / position source / estimator is
selectable by name from the config and builds a working env; importing a registry alone fills it."""

from __future__ import annotations

import json

import pytest
import torch

from tests.helpers import CONF, compose, train_kwargs
from uwmarl.config import to_object
from uwmarl.envs import make_env
from uwmarl.envs.scenario import clearance
from uwmarl.envs.target_feed import (
    SOURCES,
    LocalizerSource,
    NoisySource,
    TruthSource,
    estimator_names,
)
from uwmarl.envs.target_motion import TARGET_MOTIONS
from uwmarl.fusion.estimators import TrainedLocalizer
from uwmarl.fusion.sources import ESTIMATORS, GridMatchEstimator
from uwmarl.localization.config import LocalizerConfig
from uwmarl.localization.models import MODELS, build_model, model_kwargs
from uwmarl.rl.checkpoint import CHECKPOINT, load_checkpoint
from uwmarl.rl.registry import ALGORITHMS, algorithm_spec
from uwmarl.rl.train import train

algorithm_spec("masac")  # fills the registry
NAMES = sorted(ALGORITHMS)


@pytest.mark.parametrize("name", NAMES)
def test_every_algorithm_runs_two_quick_epochs(name, tmp_path):
    cfg = compose(f"algorithm={name}")
    row = train(**train_kwargs(cfg, tmp_path))
    hist = json.loads((tmp_path / "history.json").read_text())
    assert [r["epoch"] for r in hist] == [1, 2]
    assert row["updates"] > 0
    assert row["frames"] == 2 * cfg.train.num_envs * cfg.train.steps_per_epoch
    assert any(k.startswith("loss/") for k in row) and "eval/track_ratio" in row
    state = load_checkpoint(tmp_path / CHECKPOINT, algorithm=name)
    assert state["epoch"] == 2


def test_registry_is_complete_on_import():
    """Importing the registry alone (a fresh interpreter, nothing primed) gives every algorithm
    that conf/algorithm/ offers."""
    import subprocess
    import sys

    code = "from uwmarl.rl.registry import ALGORITHMS; print(' '.join(sorted(ALGORITHMS)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == sorted(p.stem for p in (CONF / "algorithm").glob("*.yaml"))


@pytest.mark.parametrize("name", sorted(p.stem for p in (CONF / "localizer").glob("*.yaml")))
def test_every_localizer_composes_and_is_registered(name):
    cfg = compose(f"localizer={name}", config="config", profile=None)
    loc = to_object(cfg.localizer)
    assert isinstance(loc, LocalizerConfig) and loc.name == name and loc.name in MODELS
    assert loc.adam_eps == 1e-8 and loc.batch_size == 256  # Table I


@pytest.mark.parametrize("name", sorted(MODELS))
@pytest.mark.parametrize("head", ["dense", "separable"])
@pytest.mark.parametrize("shape", [(9, 1, 40), (7, 2, 16), (9, 4, 8)])
def test_logits_shape_and_gradients(name, head, shape):
    torch.manual_seed(0)
    cfg = LocalizerConfig(name=name, channels=[8, 8, 8, 8, 8], hidden=[16], rnn_hidden=16,
                          head=head)
    model = build_model(name, input_shape=shape, n_classes=35, grid_shape=(5, 7),
                        **model_kwargs(name, cfg))
    x = torch.randn(5, *shape)
    out = model(x)
    assert out.shape == (5, 35) and out.dtype == torch.float32
    out.logsumexp(-1).sum().backward()
    grads = [p.grad for p in model.parameters()]
    assert all(g is not None and torch.isfinite(g).all() for g in grads)
    assert sum(float(g.abs().sum()) for g in grads) > 0


def _env(*overrides: str, num_envs: int = 4):
    """The env of the shared root config with ``overrides``, built through ``make_env``."""
    return make_env(compose(*overrides, config="config", profile=None), num_envs=num_envs, seed=0)


@pytest.mark.parametrize("motion", sorted(TARGET_MOTIONS))
def test_every_target_motion_is_selectable_and_runs(motion):
    """``env.target.motion=<name>`` builds that motion model; 40 steps keep the target finite,
    in the site and out of the obstacles (open water at the start)."""
    env = _env(f"env.target.motion={motion}", "env.random_start=true")
    assert type(env.motion) is TARGET_MOTIONS[motion]
    td = env.rollout(40, break_when_any_done=False)
    pos = td["next", "info", "target_position"]
    assert torch.isfinite(pos).all()
    assert clearance(pos, env.bounds, env.centres, env.radii).min().item() > 0.0


# what each registered source / estimator builds, and the overrides that make an estimator
# buildable: a newly registered name must add itself here
SOURCE_CLASS = {"truth": TruthSource, "noisy": NoisySource, "localizer": LocalizerSource}
ESTIMATOR_SETUP = {
    "grid_match": (GridMatchEstimator, lambda ckpt: []),
    "trained": (TrainedLocalizer, lambda ckpt: ["env.source.localizer.sensors_per_line=8",
                                               f"env.source.localizer.checkpoint={ckpt}"]),
}


@pytest.mark.parametrize("kind", sorted(SOURCES))
def test_every_position_source_is_selectable_and_runs(kind):
    """``env.source.kind=<name>`` builds that source; its estimates are finite and near the truth
    (noisy: 1 m std; localizer: grid match on the 1 m grid)."""
    assert kind in SOURCE_CLASS, f"source {kind!r} registered without a test entry here"
    env = _env(f"env.source.kind={kind}")
    assert type(env.source) is SOURCE_CLASS[kind]
    td = env.rollout(3, break_when_any_done=False)
    err = td["next", "info", "localization_error"]
    assert torch.isfinite(td["next", "info", "target_estimate"]).all()
    assert err.max().item() < {"truth": 1e-6, "noisy": 6.0, "localizer": 1.5}[kind]


@pytest.mark.parametrize("name", sorted(ESTIMATORS))
def test_every_estimator_is_selectable_and_builds(name, request):
    """``env.source.localizer.estimator=<name>`` is accepted by validation and builds an env whose
    localizer source uses that estimator; its estimates are within a few cells of the truth."""
    assert name in estimator_names()
    assert name in ESTIMATOR_SETUP, f"estimator {name!r} registered without a test entry here"
    cls, overrides = ESTIMATOR_SETUP[name]
    ckpt = request.getfixturevalue("tracking_localizer")[0] if name == "trained" else None
    env = _env("env.source.kind=localizer", f"env.source.localizer.estimator={name}",
               *overrides(ckpt))  # fmt: skip
    assert isinstance(env.source, LocalizerSource) and type(env.source.estimator) is cls
    td = env.rollout(3, break_when_any_done=False)
    assert float(td["next", "info", "localization_error"].median()) < 12.5 * 2**0.5
