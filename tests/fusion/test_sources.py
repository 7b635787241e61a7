"""Target-position sources of the env: truth, noisy, and the localizer source (grid match on a
stand-in field, then on the physics field)."""

from __future__ import annotations

import pytest
import torch

from tests.helpers import Const, make, train_cfg
from uwmarl.envs import AUVTrackingEnv
from uwmarl.envs.config import SourceConfig
from uwmarl.envs.target_feed import LocalizerSource
from uwmarl.fusion.sources import GridMatchEstimator, tracking_sensors

SITE = (-25.0, 25.0, -25.0, 25.0)


def test_truth_and_noisy_sources():
    env = make(num_envs=256, source=SourceConfig(kind="noisy", noise_std_m=0.5))
    td = env.rollout(3)
    err = td["next", "info", "target_estimate"] - td["next", "info", "target_position"]
    assert err.std().item() == pytest.approx(0.5, rel=0.1)
    assert td["next", "info", "localization_error"].mean().item() > 0.3


def fake_field(sensors):
    """A smooth stand-in for the dipole field: complex (B, R, 3) from 1 / r^3-like terms."""
    rec = sensors[:, :2]

    def field(xy):
        d = xy.unsqueeze(-2) - rec  # (B, R, 2)
        r2 = (d**2).sum(-1) + 20.0**2
        ex, ey = d[..., 0] / r2**1.5, d[..., 1] / r2**1.5
        ez = 1.0 / r2
        return torch.stack([ex, ey, ez], -1).to(torch.complex128) * (1 + 0.5j)

    return field


def fake_noise(field, eta, generator):
    """Eq 16 stand-in: E + |E| eta u, u ~ U[-1, 1]."""
    u = 2 * torch.rand(field.shape, generator=generator, dtype=torch.float64) - 1
    return field + field.abs() * eta * u


def test_grid_match_estimator_recovers_positions():
    sensors = tracking_sensors(SITE, 4, 10, 20.0)
    assert sensors.shape == (40, 3) and sensors[:, 2].eq(20.0).all()
    field = fake_field(sensors)
    est = GridMatchEstimator(field, SITE, 1.0)
    xy = torch.tensor([[-14.5, 20.5], [3.5, -7.5], [12.3, 4.8]], dtype=torch.float64)
    out = est(field(xy))
    assert (out - xy).abs().max().item() <= 0.5 + 1e-9  # nearest grid point (1 m spacing)


def test_localizer_source_refreshes_every_k_steps():
    sensors = tracking_sensors(SITE, 4, 10, 20.0)
    field = fake_field(sensors)
    calls = []

    def estimator(readings):
        calls.append(readings.shape)
        assert readings.dtype == torch.complex128 and readings.shape[1:] == (40, 3)
        return GridMatchEstimator(field, SITE, 1.0)(readings)

    # no capture respawn: a respawned target is only seen at the next refresh, which would
    # break the staleness bound below by the jump
    cfg = dict(source=SourceConfig(kind="localizer"), capture_reset=False)
    cfg["source"].localizer.refresh_every = 5
    env = AUVTrackingEnv(train_cfg(**cfg), num_envs=3, estimator=estimator, field_fn=field,
                         noise_fn=fake_noise)  # fmt: skip
    assert isinstance(env.source, LocalizerSource)
    td = env.rollout(12, Const(torch.zeros(2, 2)), break_when_any_done=False, auto_reset=True)
    est = td["next", "info", "target_estimate"][0]
    # held between refreshes (steps 5 and 10), changes at them
    assert torch.equal(est[0], est[3]) and torch.equal(est[5], est[8])
    assert not torch.equal(est[3], est[4])
    err = td["next", "info", "localization_error"]
    assert err.max().item() < 1.0 + 5 * 0.2 * 1.0 + 0.5  # grid + staleness (5 steps at 1 m/s)


def _exact_source(predict: str, k: int, max_speed: float = 2.0) -> LocalizerSource:
    """A localizer source whose fixes are exact: the 'field' carries the position itself."""
    field = lambda xy: xy.to(torch.complex128).unsqueeze(-2)  # noqa: E731  (B, 1, 2)
    return LocalizerSource(field, lambda e, eta, g: e, lambda r: r[:, 0].real, eta=0.0,
                           refresh_every=k, predict=predict, dt_s=0.2,
                           max_speed_mps=max_speed)  # fmt: skip


@pytest.mark.parametrize("k", [1, 5, 10])
def test_predictors_on_a_straight_run(k):
    """A target at constant velocity v (0.6, -0.8) m/s and exact fixes every k steps: ``hold``
    lags by v times the fix's age, ``constant_velocity`` is exact from the second fix on
    (before it, it holds: no velocity yet); the fix itself is the same for both."""
    v = torch.tensor([[0.6, -0.8], [-1.0, 0.0]], dtype=torch.float64)
    x0 = torch.tensor([[-5.0, 3.0], [10.0, -2.0]], dtype=torch.float64)
    g = torch.Generator().manual_seed(0)
    srcs = {p: _exact_source(p, k) for p in ("hold", "constant_velocity")}
    state = {p: s.reset(x0, g) for p, s in srcs.items()}
    assert all(set(state[p]) == set(srcs[p].state_keys) for p in srcs)  # what the env allocates
    for t in range(1, 4 * k + 1):
        true = x0 + v * 0.2 * t
        count = torch.full((2,), t)
        state = {p: srcs[p].step(true, state[p], count, g) for p in srcs}
        age = t % k
        last_fix = x0 + v * 0.2 * (t - age)
        torch.testing.assert_close(state["hold"]["est"], last_fix, rtol=0, atol=1e-12)
        torch.testing.assert_close(state["constant_velocity"]["fix"], last_fix, rtol=0, atol=1e-12)
        expect = true if t >= k else x0  # the first k steps have one fix only
        torch.testing.assert_close(state["constant_velocity"]["est"], expect, rtol=0, atol=1e-12)


def test_constant_velocity_is_capped():
    """A 20 m jump between two fixes (a respawn or a gross fix) extrapolates at the cap."""
    src = _exact_source("constant_velocity", 5, max_speed=1.5)
    g = torch.Generator().manual_seed(0)
    x = torch.zeros(1, 2, dtype=torch.float64)
    state = src.reset(x, g)
    jumped = torch.tensor([[20.0, 0.0]], dtype=torch.float64)
    for t in range(1, 8):
        state = src.step(jumped, state, torch.full((1,), t), g)
    torch.testing.assert_close(state["vel"], torch.tensor([[1.5, 0.0]], dtype=torch.float64))
    torch.testing.assert_close(state["est"], jumped + torch.tensor([[1.5 * 0.2 * 2, 0.0]],
                                                                  dtype=torch.float64))


def test_constant_velocity_in_the_env():
    """Through the env (random-waypoint targets at 1 m/s, fixes to 0.25 m every 10 steps):
    extrapolating the fixes tracks the moving target better than holding them, which lags by
    up to 1.8 m."""
    sensors = tracking_sensors(SITE, 4, 10, 20.0)
    field = fake_field(sensors)
    grid = GridMatchEstimator(field, SITE, 0.25)
    err = {}
    for predict in ("hold", "constant_velocity"):
        cfg = dict(source=SourceConfig(kind="localizer"), capture_reset=False)
        cfg["source"].localizer.refresh_every = 10
        cfg["source"].localizer.predict = predict
        env = AUVTrackingEnv(train_cfg(**cfg), num_envs=4, seed=3, estimator=grid,
                             field_fn=field, noise_fn=lambda e, eta, g: e)  # fmt: skip
        td = env.rollout(60, Const(torch.zeros(2, 2)), break_when_any_done=False)
        err[predict] = td["next", "info", "localization_error"][:, 20:].mean().item()
    assert 0.6 < err["hold"] < 1.2  # mean lag of ages 0..9 steps at 1 m/s: 0.9 m
    assert err["constant_velocity"] < 0.4 * err["hold"]


def test_localizer_source_with_the_physics_field():
    """The default localizer source reads the physics stage's HED field (eq 14, the exact
    quadrature as reference) at its 40 seafloor sensors, and grid-matches it to within the 1 m
    grid at eta = 0.1."""
    from uwmarl.physics import hed_field  # the project's own module: never skipped

    cfg = train_cfg(source=SourceConfig(kind="localizer"))
    env = AUVTrackingEnv(cfg, num_envs=4, seed=0)
    td = env.reset()
    err = td["info", "localization_error"]
    assert err.max().item() < 1.5  # 1 m grid, eta = 0.1
    ph = cfg.source.localizer.physics
    xy = td["info", "target_position"].double()
    src = torch.cat([xy, torch.full((4, 1), ph.source_depth_m, dtype=torch.float64)], -1)
    sensors = env.source.sensors_xyz
    assert sensors.shape == (40, 3) and sensors[:, 2].eq(ph.depth_m[1]).all()
    exact = hed_field(src, sensors, moment=ph.moment_am, heading=ph.heading_rad,
                      **ph.field_kwargs())  # fmt: skip
    fast = env.source.field_fn(xy)
    assert float((fast - exact).abs().max() / exact.abs().max()) < 1e-4
