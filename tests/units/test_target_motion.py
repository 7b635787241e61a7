"""Target motion models: the scripted loop at constant speed, the evasive target, staying in the
site and out of obstacles, free-point sampling."""

from __future__ import annotations

import pytest
import torch

from tests.helpers import Const, make, train_cfg
from uwmarl.envs import AUVTrackingEnv
from uwmarl.envs.config import TargetConfig
from uwmarl.envs.scenario import clearance, sample_free_points, site_bounds
from uwmarl.envs.target_motion import Arena, EvasiveMotion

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


def test_flee_fraction_splits_the_batch_into_fleeing_and_wandering_rows():
    arena = Arena(site_bounds(SITE), torch.zeros(0, 2), torch.zeros(0))
    m = EvasiveMotion(arena, speed_mps=1.0, dt_s=0.2, avoid_distance_m=3.0, clearance_m=2.0,
                      flee_radius_m=8.0, flee_fraction=0.4)  # fmt: skip
    pos = torch.zeros(5, 2)
    state = {"pos": pos, "goal": torch.tensor([[0.0, 10.0]]).expand(5, 2)}
    auv = torch.tensor([[[2.0, 0.0]]]).expand(5, 1, 2)  # within the flee radius of every target
    d = m.desired(state, auv)
    assert torch.equal(d[:2], torch.tensor([[-1.0, 0.0]]).expand(2, 2))  # round(0.4 * 5) = 2 flee
    assert torch.equal(d[2:], torch.tensor([[0.0, 1.0]]).expand(3, 2))  # the rest head to the goal
    m.flee_fraction = 1.0
    assert torch.equal(m.desired(state, auv), torch.tensor([[-1.0, 0.0]]).expand(5, 2))


def test_free_point_sampling_keeps_clearance_and_distance():
    g = torch.Generator().manual_seed(0)
    bounds = site_bounds(SITE)
    centres = torch.tensor([[-20.0, 10.0], [0.0, 10.0]])
    radii = torch.tensor([2.0, 2.0])
    away = torch.zeros(500, 1, 2)
    pts = sample_free_points(500, bounds, centres, radii, 2.0, g, away_from=away, min_dist=8.0)
    assert clearance(pts, bounds, centres, radii).min().item() >= 2.0
    assert pts.norm(dim=-1).min().item() >= 8.0
