"""A localizer trained by the localization stage drives the tracking env's target source."""

import math

import pytest
import torch

from uwmarl.config import PhysicsConfig
from uwmarl.envs import AUVTrackingEnv, EnvConfig
from uwmarl.envs.config import LocalizerFeedConfig, SourceConfig
from uwmarl.fusion.estimators import TrainedLocalizer
from uwmarl.physics import FieldTable, add_noise
from uwmarl.utils import ConfigError


def test_estimator_maps_readings_to_positions(tracking_localizer):
    path, spec = tracking_localizer
    est = TrainedLocalizer(path, sensors_xyz=spec.sensors())
    table = FieldTable(spec.sensors(), source_depth=5.0, freq=5.0, depth=(0.0, 20.0),
                       conductivity=(1e-8, 3.33, 1.0), r_max=100.0)
    g = torch.Generator().manual_seed(3)
    xy = (torch.rand(200, 2, generator=g, dtype=torch.float64) - 0.5) * 44.0
    readings = add_noise(table(xy), 0.1, generator=g)
    out = est(readings)
    assert out.shape == (200, 2) and out.dtype == torch.float64
    err = (out - xy).norm(dim=-1)
    assert float(err.median()) < 12.5  # within about a cell (chance would be ~20 m)


def _env_cfg(path, per_line=8, seabed=1.0):
    loc = LocalizerFeedConfig(
        physics=PhysicsConfig(freq_hz=5.0, depth_m=[0.0, 20.0],
                              conductivity_s_per_m=[1e-8, 3.33, seabed]),
        n_lines=1, sensors_per_line=per_line, estimator="trained", checkpoint=path,
        refresh_every=1,
    )
    return EnvConfig(source=SourceConfig(kind="localizer", localizer=loc), max_steps=20)


def test_env_runs_on_the_trained_localizer(tracking_localizer):
    path, _ = tracking_localizer
    env = AUVTrackingEnv(_env_cfg(path), num_envs=4, seed=0)
    td = env.rollout(10, break_when_any_done=False)
    err = td["next", "info", "localization_error"]
    assert torch.isfinite(err).all()
    assert float(err.median()) < 12.5 * math.sqrt(2)


def test_mismatched_sensor_layout_is_one_line(tracking_localizer):
    path, _ = tracking_localizer
    with pytest.raises(ConfigError, match="sensor layout") as exc:
        AUVTrackingEnv(_env_cfg(path, per_line=10), num_envs=1)
    assert "\n" not in str(exc.value)


def test_another_earth_model_is_one_line(tracking_localizer):
    """A localizer trained on a 1 S/m seabed is refused by an env whose seabed is 0.1 S/m."""
    path, _ = tracking_localizer
    with pytest.raises(ConfigError, match=r"physics.conductivity_s_per_m") as exc:
        AUVTrackingEnv(_env_cfg(path, seabed=0.1), num_envs=1)
    assert "\n" not in str(exc.value)


def test_trained_estimator_needs_a_checkpoint():
    with pytest.raises(ConfigError, match="checkpoint"):
        AUVTrackingEnv(_env_cfg(None), num_envs=1)


def test_corrupt_checkpoint_is_refused(tracking_localizer, tmp_path):
    path, _ = tracking_localizer
    bad = tmp_path / "best.pt"
    bad.write_bytes(open(path, "rb").read()[:-10])
    (tmp_path / "best.pt.sha256").write_text(open(path + ".sha256").read())
    with pytest.raises(ConfigError, match="corrupt"):
        TrainedLocalizer(str(bad))
