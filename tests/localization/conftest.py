"""Small sites that keep the localization tests fast."""

from __future__ import annotations

import pytest

from uwmarl.localization.dataset import DatasetSpec
from uwmarl.localization.experiment import DataPlan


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
    spec_keys = set(DatasetSpec.__dataclass_fields__)
    spec = tiny_spec(**{k: v for k, v in overrides.items() if k in spec_keys})
    base = dict(
        n_train=1500, n_val=300, n_test=300, seed=0, noise_eta=0.1, noise_floor_v_per_m=0.0,
        representation="logamp_phase", resample_noise=True,
        cache_dir=None if cache_dir is None else str(cache_dir),
    )
    rest = {k: v for k, v in overrides.items() if k not in spec_keys}
    return DataPlan(spec=spec, **(base | rest))


@pytest.fixture
def cache_dir(tmp_path):
    return tmp_path / "cache"


@pytest.fixture(scope="session")
def make_spec():
    return tiny_spec


@pytest.fixture(scope="session")
def make_plan():
    return tiny_plan
