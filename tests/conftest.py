"""Shared pytest setup: a small thread count on the 2-core CI machine, and the shared fixtures."""

import os

import pytest
import torch

from tests.helpers import tiny_plan, tiny_spec
from uwmarl.localization.config import LocalizerConfig
from uwmarl.localization.dataset import DatasetSpec
from uwmarl.localization.experiment import DataPlan, EvalOptions, train_run
from uwmarl.localization.models import model_kwargs

#: the tracking site of Table I and the 20 m sea the tracking-site localizer is trained on
TRACKING_SITE = (-25.0, 25.0, -25.0, 25.0)
TRACKING_PHYSICS = dict(freq_hz=5.0, depth_m=(0.0, 20.0), conductivity_s_per_m=(1e-8, 3.33, 1.0),
                        source_depth_m=5.0, moment_am=1.0, heading_rad=0.0)

#: one torch thread per pytest-xdist worker (``make test`` runs one worker per core), two otherwise
torch.set_num_threads(1 if os.environ.get("PYTEST_XDIST_WORKER") else 2)


@pytest.fixture
def cache_dir(tmp_path):
    """A dataset cache folder that does not exist yet."""
    return tmp_path / "cache"


@pytest.fixture(scope="session")
def make_spec():
    """:func:`tests.helpers.tiny_spec`: a 16-class site with one line of 8 sensors."""
    return tiny_spec


@pytest.fixture(scope="session")
def make_plan():
    """:func:`tests.helpers.tiny_plan`: a data plan on that site."""
    return tiny_plan


@pytest.fixture(scope="session")
def tracking_localizer(tmp_path_factory):
    """(checkpoint path, DatasetSpec) of a small CNN trained on the tracking site: 12.5 m cells
    (16 classes), one line of 8 sensors, 20 m of water."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    spec = DatasetSpec(site_m=TRACKING_SITE, cell_m=12.5, n_lines=1, sensors_per_line=8,
                       line_y_m=None, sampling="uniform", **TRACKING_PHYSICS)  # fmt: skip
    plan = DataPlan(spec=spec, n_train=2000, n_val=300, n_test=300, seed=0, noise_eta=0.1,
                    noise_floor_v_per_m=0.0, representation="logamp_phase",
                    resample_noise=True, cache_dir=None)
    cfg = LocalizerConfig(name="cnn", channels=[16, 16, 32, 32, 32], hidden=[64])
    out = tmp_path_factory.mktemp("loc")
    m = train_run(plan, name="cnn", model_kwargs=model_kwargs("cnn", cfg), epochs=10,
                  batch_size=64, lr=3e-3, adam_eps=1e-8, lr_schedule="cosine", weight_decay=0.0,
                  evaluation=EvalOptions(eval_batch_size=512, n_inversion=0, n_crlb=0), seed=0,
                  out_dir=out,
                  progress=False)
    torch.set_num_threads(threads)
    assert m["test/accuracy"] > 0.5
    return str(out / "checkpoints" / "best.pt"), spec
