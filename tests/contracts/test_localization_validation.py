"""Bad localization values (data plan, label grid, sensor layout, model name, activation) are
one-line ConfigErrors naming the key."""

import pytest

from tests.helpers import compose
from uwmarl.config import to_object
from uwmarl.localization.config import LocalizerConfig
from uwmarl.localization.experiment import DataPlan
from uwmarl.localization.layout import LabelGrid, sensor_positions
from uwmarl.localization.models import build_model, model_kwargs
from uwmarl.utils.errors import ConfigError

SITE = [-2000.0, 2000.0, -2000.0, 2000.0]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"cell_m": 0.0}, "data.cell_m must be > 0"),
        ({"cell_m": -5.0}, "data.cell_m must be > 0"),
        ({"cell_m": 300.0}, "does not tile"),
        ({"cell_m": 5000.0}, "does not tile"),
        ({"site_m": [0.0, -1.0, 0.0, 1.0]}, "data.site_m"),
    ],
)
def test_bad_grid_is_a_one_line_config_error(kwargs, match):
    args = {"site_m": SITE, "cell_m": 100.0} | kwargs
    with pytest.raises(ConfigError, match=match) as e:
        LabelGrid.build(**args)
    assert "\n" not in str(e.value)


def test_bad_layout_values():
    with pytest.raises(ConfigError, match="data.line_y_m value 3000"):
        sensor_positions(site_m=SITE, n_lines=1, sensors_per_line=4, line_y_m=[3000.0],
                         seafloor_m=50.0)
    with pytest.raises(ConfigError, match="data.n_lines"):
        sensor_positions(site_m=SITE, n_lines=0, sensors_per_line=4, line_y_m=None,
                         seafloor_m=50.0)


def test_unknown_model_and_activation():
    with pytest.raises(ConfigError, match="unknown localizer 'resnet'"):
        build_model("resnet", input_shape=(9, 1, 40), n_classes=4)
    cfg = LocalizerConfig(activation="swish")
    with pytest.raises(ConfigError, match="localizer.activation"):
        build_model("cnn", input_shape=(9, 1, 40), n_classes=4, **model_kwargs("cnn", cfg))


@pytest.mark.parametrize(
    ("override", "match"),
    [
        ("data.cell_m=0", "data.cell_m must be > 0"),
        ("data.cell_m=-100", "data.cell_m must be > 0"),
        ("data.cell_m=300", "does not tile"),
        ("data.noise_eta=-0.1", "data.noise_eta"),
        ("data.sampling=grid", "data.sampling"),
        ("data.representation=raw", "data.representation"),
        ("physics.source_depth_m=80", "physics.source_depth_m"),
    ],
)
def test_bad_data_values_are_one_line_errors(override, match):
    cfg = compose(override, config="config", profile=None)
    with pytest.raises(ConfigError, match=match) as e:
        DataPlan.from_config(to_object(cfg.data), to_object(cfg.physics))
    assert "\n" not in str(e.value)
