"""Every localizer / data / experiment option composes, validates and converts to its schema."""

import pytest

from tests.helpers import CONF, compose
from uwmarl.config import to_object
from uwmarl.localization.experiment import DataPlan


def _compose(*overrides, hydra=False, profile=None):
    """The shared root config (``config.yaml``) with its own default profile unless told."""
    return compose(*overrides, config="config", profile=profile, hydra=hydra)


@pytest.mark.parametrize("name", sorted(p.stem for p in (CONF / "data").glob("*.yaml")))
@pytest.mark.parametrize("profile", ["default", "quick"])
def test_every_data_profile_gives_a_valid_plan(name, profile):
    physics = "shallow20m" if "tracking" in name else "sea50m"
    cfg = _compose(f"data={name}", f"physics={physics}", profile=profile)
    plan = DataPlan.from_config(to_object(cfg.data), to_object(cfg.physics))
    assert plan.spec.grid().n_classes >= 1600
    if profile == "quick":
        assert plan.n_train <= 5000 and cfg.localizer.epochs <= 5


def test_sites_of_the_paper():
    cfg = _compose()
    plan = DataPlan.from_config(to_object(cfg.data), to_object(cfg.physics))
    assert plan.spec.site_m == (-2000.0, 2000.0, -2000.0, 2000.0) and plan.spec.cell_m == 100
    assert plan.noise_eta == 0.1 and plan.input_shape == (9, 1, 40)
    cfg = _compose("+experiment=tracking50m")
    plan = DataPlan.from_config(to_object(cfg.data), to_object(cfg.physics))
    assert plan.spec.site_m == (-25.0, 25.0, -25.0, 25.0) and plan.spec.cell_m <= 1.0
    assert plan.spec.seafloor_m == 20.0


@pytest.mark.parametrize("name", sorted(p.stem for p in (CONF / "experiment").glob("*.yaml")))
def test_every_experiment_composes_with_its_sweep(name):
    cfg = _compose(f"+experiment={name}", hydra=True)
    DataPlan.from_config(to_object(cfg.data), to_object(cfg.physics))
    to_object(cfg.localizer)
    params = cfg.hydra.sweeper.get("params")
    if name != "tracking50m":
        assert params, f"experiment {name} defines no sweep"
        for key, values in params.items():  # every swept value composes too
            for v in str(values).split(","):
                sub = _compose(f"+experiment={name}", f"{key}={v}")
                DataPlan.from_config(to_object(sub.data), to_object(sub.physics))
