"""Target motion models and target-position sources (truth, noisy, localizer)."""

from __future__ import annotations

import pytest
import torch

from tests.helpers import Const, make, train_cfg
from uwmarl.envs import AUVTrackingEnv
from uwmarl.envs.config import SourceConfig, TargetConfig
from uwmarl.envs.scenario import clearance, sample_free_points, site_bounds
from uwmarl.envs.target_feed import LocalizerSource
from uwmarl.fusion.sources import GridMatchEstimator, tracking_sensors

SITE = (-25.0, 25.0, -25.0, 25.0)


def _target_track(env, steps):
    td = env.rollout(steps, Const(torch.zeros(env.n_agents, 2)), break_when_any_done=False)
    return td["next", "info", "target_position"], td


def test_scripted_target_follows_its_loop_at_constant_speed():
    env = make(num_envs=1, auv_starts_m=[[-24.0, -24.0], [-24.0, -20.0]], max_steps=1000)
    pos, _ = _target_track(env, 400)
    step = (pos[0, 1:] - pos[0, :-1]).norm(dim=-1)
    assert step.max().item() == pytest.approx(1.0 * 0.2, rel=1e-4)  # 1 m/s, dt 0.2 s
    wps = torch.tensor(env.config.target.waypoints_m)
    # visits the next waypoints of the loop in order
    for wp in wps[1:4]:
        assert (pos[0] - wp).norm(dim=-1).min().item() < 0.6


@pytest.mark.parametrize("motion", ["random_waypoints", "evasive", "scripted"])
def test_targets_stay_in_the_site_and_out_of_obstacles(motion):
    env = AUVTrackingEnv(train_cfg(target=TargetConfig(motion=motion), capture_reset=False,
                                   terminate_on_exit=False, terminate_on_collision=False),
                         num_envs=16, seed=1)  # fmt: skip
    pos, _ = _target_track(env, 200)
    c = clearance(pos, env.bounds, env.centres, env.radii)
    assert c.min().item() > 0.0


def test_evasive_target_flees_the_nearest_auv():
    cfg = dict(n_agents=1, obstacles_m=[], auv_starts_m=[[0.0, 0.0]], target_start_m=[3.0, 0.0])
    env = make(num_envs=1, target=TargetConfig(motion="evasive", speed_mps=1.5), **cfg)
    pos, _ = _target_track(env, 10)
    assert pos[0, -1, 0].item() == pytest.approx(3.0 + 1.5 * 0.2 * 10, abs=1e-3)
    env = make(num_envs=1, target=TargetConfig(motion="static"), **cfg)
    pos, _ = _target_track(env, 10)
    assert pos[0, -1].tolist() == [3.0, 0.0]


def test_free_point_sampling_keeps_clearance_and_distance():
    g = torch.Generator().manual_seed(0)
    bounds = site_bounds(SITE)
    centres = torch.tensor([[-20.0, 10.0], [0.0, 10.0]])
    radii = torch.tensor([2.0, 2.0])
    away = torch.zeros(500, 1, 2)
    pts = sample_free_points(500, bounds, centres, radii, 2.0, g, away_from=away, min_dist=8.0)
    assert clearance(pts, bounds, centres, radii).min().item() >= 2.0
    assert pts.norm(dim=-1).min().item() >= 8.0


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


def test_localizer_source_with_the_physics_field():
    pytest.importorskip("uwmarl.physics")
    cfg = train_cfg(source=SourceConfig(kind="localizer"))
    env = AUVTrackingEnv(cfg, num_envs=4, seed=0)
    td = env.reset()
    err = td["info", "localization_error"]
    assert err.max().item() < 1.5  # 1 m grid, eta = 0.1


def test_capture_hold_respawns_after_k_steps_in_range():
    """capture_reset with capture_hold_steps=3: a static target 1.5 m from AUV 0 stays for two
    steps in range and is respawned (elsewhere, >= respawn_min_dist_m away) on the third."""
    from uwmarl.envs import AUVTrackingEnv
    from uwmarl.envs.config import EnvConfig, TargetConfig

    cfg = EnvConfig(capture_reset=True, capture_hold_steps=3, target_start_m=[-16.5, 20.5],
                    target=TargetConfig(motion="static"))  # fmt: skip
    env = AUVTrackingEnv(cfg, num_envs=1, seed=0)
    td = env.reset()
    start = td["info", "target_position"].clone()
    for k in range(1, 4):
        td.set(("agents", "action"), torch.zeros(1, 2, 2))
        out = env.step(td)
        pos = out["next", "info", "target_position"]
        caps = int(out["next", "info", "captures"])
        if k < 3:
            assert torch.equal(pos, start) and caps == 0, k
        else:
            assert not torch.equal(pos, start) and caps == 1
            d = (out["next", "agents", "info", "pose"][0, :, :2] - pos).norm(dim=-1)
            assert float(d.min()) >= cfg.respawn_min_dist_m
        td = out["next"]
