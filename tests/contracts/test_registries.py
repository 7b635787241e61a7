"""Registries are complete: every registered algorithm trains, every registered localizer
composes, builds and passes gradients, and importing a registry alone fills it."""

from __future__ import annotations

import json

import pytest
import torch

from tests.helpers import CONF, compose, train_kwargs
from uwmarl.config import to_object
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
