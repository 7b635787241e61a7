"""The TorchRL contract: specs, keys, partial resets, truncation vs termination, captures."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from tests.helpers import Const, make, train_cfg
from uwmarl.envs import AUVTrackingEnv
from uwmarl.envs.config import TargetConfig


@pytest.mark.parametrize("n_agents", [1, 2, 4])
@pytest.mark.parametrize("num_envs", [1, 8])
@pytest.mark.parametrize("mode", ["paper", "train"])
def test_check_env_specs(n_agents, num_envs, mode):
    if mode == "paper":
        env = make(num_envs=num_envs, n_agents=n_agents)
    else:
        env = AUVTrackingEnv(train_cfg(n_agents=n_agents), num_envs=num_envs)
    check_env_specs(env, seed=0)


def test_spec_tree_shapes_and_group_map():
    env = make(num_envs=3, n_agents=4)
    k = env.n_obstacles
    assert env.group_map == {"agents": ["auv_0", "auv_1", "auv_2", "auv_3"]}
    assert env.n_agents == 4
    obs = env.full_observation_spec_unbatched
    assert obs["agents", "observation"].shape == (4, 10 + 3 * 3 + 4 * k)
    assert obs["state"].shape == (7 * 4 + 6 + 3 * k,)
    assert env.full_action_spec_unbatched["agents", "action"].shape == (4, 2)
    assert env.full_reward_spec_unbatched["agents", "reward"].shape == (4, 1)
    assert set(env.done_keys) == {
        "done", "terminated", "truncated",
        ("agents", "done"), ("agents", "terminated"), ("agents", "truncated"),
    }  # fmt: skip
    act = env.full_action_spec["agents", "action"]
    assert act.space.low.min().item() == -1.0 and act.space.high.max().item() == 1.0
    td = env.rollout(5, break_when_any_done=False)
    assert (
        td["next", "agents", "reward"].shape == td["next", "agents", "done"].shape == (3, 5, 4, 1)
    )
    obs_val = td["next", "agents", "observation"]
    assert obs_val.abs().max().item() < 3.0, "observations are normalised"


def test_partial_reset_leaves_other_envs_untouched():
    env = AUVTrackingEnv(train_cfg(), num_envs=4, seed=3)
    td = env.reset()
    td = env.rollout(6, break_when_any_done=False, auto_reset=False, tensordict=td)[..., -1]
    nxt = td["next"]
    before = (env._eta.clone(), env._tgt["pos"].clone(), env._t.clone())
    reset = torch.tensor([[False], [True], [False], [False]])
    out = env.reset(nxt.clone().set("_reset", reset))
    keep = torch.tensor([0, 2, 3])
    assert torch.equal(env._eta[keep], before[0][keep])
    assert torch.equal(env._tgt["pos"][keep], before[1][keep])
    assert torch.equal(env._t[keep], before[2][keep]) and env._t[1].item() == 0
    assert torch.equal(out["state"][keep], nxt["state"][keep])
    assert torch.equal(out["agents", "observation"][keep], nxt["agents", "observation"][keep])
    assert not torch.equal(out["state"][1], nxt["state"][1])
    # the agent-level reset key works as well
    out2 = env.reset(
        out.clone().set(
            ("agents", "_reset"),
            torch.tensor([True, False, False, False]).view(4, 1, 1).expand(4, 2, 1),
        )
    )
    assert torch.equal(out2["state"][1:], out["state"][1:])


def test_time_limit_truncates_and_does_not_terminate():
    env = make(num_envs=2, max_steps=4, target=TargetConfig(motion="static"))
    td = env.rollout(4, Const(torch.zeros(2, 2)))
    assert td["next", "truncated"][:, -1].all() and not td["next", "terminated"].any()
    assert not td["next", "truncated"][:, :-1].any()
    assert td["next", "agents", "truncated"][:, -1].all()


def test_leaving_the_site_or_colliding_terminates():
    full_ahead = Const(torch.tensor([[1.0, 0.0]]))
    env = make(num_envs=1, n_agents=1, auv_starts_m=[[20.0, 0.0]], obstacles_m=[],
               target=TargetConfig(motion="static"))  # fmt: skip
    td = env.rollout(50, full_ahead)
    assert td["next", "terminated"][0, -1].item() and td.shape[-1] < 50
    assert td["next", "agents", "info", "pose"][0, -1, 0, 0].item() > 25.0
    env = make(num_envs=1, n_agents=1, auv_starts_m=[[-10.0, 0.0]], obstacles_m=[[-4.0, 0.0]],
               target=TargetConfig(motion="static"))  # fmt: skip
    td = env.rollout(50, full_ahead)
    assert td["next", "terminated"][0, -1].item()
    assert td["next", "agents", "info", "min_dist_obstacle"][0, -1].item() <= 0.5
    # configurable: held at the wall instead
    env = make(num_envs=1, n_agents=1, auv_starts_m=[[20.0, 0.0]], obstacles_m=[],
               terminate_on_exit=False, target=TargetConfig(motion="static"))  # fmt: skip
    td = env.rollout(50, full_ahead)
    assert td.shape[-1] == 50 and td["next", "agents", "info", "pose"][..., 0].max() <= 25.0


def test_capture_respawns_target_in_training_mode_and_counts():
    cfg = train_cfg(target_start_range_m=[5.0, 5.0], target=TargetConfig(motion="static"))
    env = AUVTrackingEnv(cfg, num_envs=1, seed=0)
    td = env.reset()
    # teleport the target next to AUV 0, then step: captured, respawned >= 8 m from every AUV
    env._tgt["pos"] = env._eta[:, 0, :2] + torch.tensor([[1.0, 0.0]])
    td.set(("agents", "action"), torch.zeros(1, 2, 2))
    out = env.step(td)["next"]
    assert out["info", "captures"].item() == 1
    assert out["agents", "info", "dist_target"].min().item() >= 8.0
    assert out["agents", "reward"][0, 0, 0].item() > 1500  # the capture step earns the r_T bonus
    # evaluation mode: no respawn, one capture per arrival
    env = make(num_envs=1, auv_starts_m=[[-18.0, 20.5], [-18.0, 17.0]],
               target_start_m=[-16.5, 20.5], target=TargetConfig(motion="static"))  # fmt: skip
    td = env.rollout(5, Const(torch.zeros(2, 2)))
    assert (
        td["next", "info", "captures"][0, -1].item() == 0
    )  # inside from the start: not a new arrival
    assert td["next", "info", "target_position"][0, -1].tolist() == [-16.5, 20.5]


def test_wrong_action_shape_names_the_key():
    env = make(num_envs=2)
    td = env.reset().set(("agents", "action"), torch.zeros(2, 2, 3))
    with pytest.raises(ValueError, match=r"\('agents', 'action'\)"):
        env.step(td)


def test_info_keys_hold_what_they_name():
    """Every documented info key is there and holds what it names, recomputed here from the pose,
    the target position and the config: distances (target, obstacle surface, team-mate centre),
    sonar detections (surface within R_det), lambda_2 of the one link (2 x its SNR, eq 12) and a
    truth source's estimate; over 100 steps of the tracker, so the values move."""
    from uwmarl.envs import HeuristicTracker, sonar

    env = make(num_envs=2, max_steps=100)
    td = env.rollout(100, HeuristicTracker(env))
    for key in ("dist_target", "min_dist_obstacle", "min_dist_teammate", "detections", "pose"):
        assert ("next", "agents", "info", key) in td.keys(True)
    for key in ("lambda2", "captures", "localization_error", "target_position", "target_estimate"):
        assert ("next", "info", key) in td.keys(True)
    nxt = td["next"]
    ai, info = nxt["agents", "info"], nxt["info"]
    xy = ai["pose"][..., :2].double()  # (B, T, N, 2)
    tgt = info["target_position"].double()
    close = dict(rtol=0, atol=1e-4)
    torch.testing.assert_close(ai["dist_target"][..., 0].double(),
                               (xy - tgt.unsqueeze(-2)).norm(dim=-1), **close)  # fmt: skip
    centres = torch.tensor(env.config.obstacles_m, dtype=torch.float64)
    surface = (xy.unsqueeze(-2) - centres).norm(dim=-1) - env.config.obstacle_radius_m
    torch.testing.assert_close(ai["min_dist_obstacle"][..., 0].double(), surface.amin(-1), **close)
    gap = (xy[..., 0, :] - xy[..., 1, :]).norm(dim=-1)  # N = 2: the one team-mate
    for i in range(2):
        torch.testing.assert_close(ai["min_dist_teammate"][..., i, 0].double(), gap, **close)
    det = (surface <= env.detection_range_m).sum(-1)
    assert torch.equal(ai["detections"][..., 0], det)
    assert len(det.unique()) >= 2, "the run should see obstacles come and go"
    s = env.config.sonar
    snr = sonar.link_snr_db(gap, f_khz=s.freq_khz, source_level_db=s.source_level_db,
                            noise_db=env.noise_db, directivity_db=s.directivity_index_db)
    lam = torch.where(snr >= s.detection_threshold_db, 2 * snr, torch.zeros_like(snr))
    torch.testing.assert_close(info["lambda2"][..., 0].double(), lam, rtol=1e-5, atol=1e-3)
    assert torch.equal(info["target_estimate"], info["target_position"])  # the truth source
    assert info["localization_error"].abs().max().item() == 0.0
    assert (info["captures"] >= 0).all() and (info["captures"].diff(dim=1) >= 0).all()


def test_agent_done_and_reward_match_the_root_where_episodes_end():
    """SACLoss reads reward and done at the agent level: their shapes match, and the agent-level
    done / terminated / truncated are the root flags, on a rollout where env 0 terminates (drives
    off the site, then auto-resets) while the others run to the time limit."""
    env = make(num_envs=4, n_agents=2, max_steps=12, obstacles_m=[],
               auv_starts_m=[[20.0, 0.0], [20.0, 4.0]], target=TargetConfig(motion="static"))

    def policy(td):  # env 0 full ahead through the x = 25 m wall, the others still
        a = torch.zeros(4, 2, 2)
        a[0, :, 0] = 1.0
        return td.set(("agents", "action"), a)

    td = env.rollout(12, policy, break_when_any_done=False)
    nxt = td["next"]
    assert nxt["agents", "reward"].shape == nxt["agents", "done"].shape == (4, 12, 2, 1)
    for flag in ("done", "terminated", "truncated"):
        assert torch.equal(nxt["agents", flag], nxt[flag].unsqueeze(-2).expand(4, 12, 2, 1)), flag
    assert nxt["terminated"][0].any() and not nxt["terminated"][1:].any()
    assert nxt["truncated"][1:, -1].all() and not nxt["done"][1:, :-1].any()


def test_near_field_block_closed_form():
    """Table I starts: AUV 0 at (-18, 20.5), AUV 1 at (-18, 17), target at (-14.5, 20.5), hull
    radius 0.5 m, near field 4 m: target 1 - 3.5/4 (AUV 0) and 0 (AUV 1, 4.95 m); team-mate
    gap 3.5 - 1 = 2.5 m -> 0.375 for both; obstacles all beyond 4 m of the hull -> 0."""
    from uwmarl.envs import AUVTrackingEnv
    from uwmarl.envs.config import EnvConfig

    env = AUVTrackingEnv(EnvConfig(obs_near_m=4.0), num_envs=1)
    obs = env.reset()["agents", "observation"][0]
    near = obs[:, env.obs_layout["near"]]
    assert env.obs_dim == 10 + 3 + 16 + 2 + 4 == obs.shape[-1]
    want = torch.tensor([[0.125, 0.375, 0, 0, 0, 0], [0.0, 0.375, 0, 0, 0, 0]])
    assert torch.allclose(near, want, atol=1e-6)
    # the base layout is unchanged by the block
    base = AUVTrackingEnv(EnvConfig(), num_envs=1).reset()["agents", "observation"][0]
    assert torch.equal(obs[:, : base.shape[-1]], base)


def test_mate_velocity_block_closed_form():
    """Team-mate motion: AUV 0 heading east at 2 m/s, AUV 1 heading north at 1 m/s (max speed
    3 m/s). AUV 0 sees v_1 - v_0 = (-2, 1) m/s in its body frame (x ahead, y to port): (-2, 1) / 3;
    AUV 1 (heading north: body x = north, y = west) sees v_0 - v_1 = (2, -1) in earth axes,
    i.e. (-1, -2) / 3 in its body frame. The block is appended: every other slice is unchanged."""
    import math

    from uwmarl.envs import AUVTrackingEnv
    from uwmarl.envs.config import EnvConfig

    env = AUVTrackingEnv(EnvConfig(obs_near_m=4.0, obs_mate_velocity=True), num_envs=1)
    td = env.reset()
    sim = env._sim()
    sim["eta"] = sim["eta"].clone()
    sim["eta"][0, :, 2] = torch.tensor([0.0, math.pi / 2])
    sim["nu"] = torch.tensor([[[2.0, 0.0, 0.0], [1.0, 0.0, 0.0]]])
    from uwmarl.envs import observation

    geo = observation.geometry(sim, env._scene, env.config.sonar)
    obs, _ = observation.observation(sim, geo, env._scene, near_m=4.0, radius_m=0.5)
    block = obs[0][:, env.obs_layout["mate_velocity"]]
    assert env.obs_dim == 10 + 3 + 16 + 2 + 4 + 2 == obs.shape[-1]
    want = torch.tensor([[-2.0, 1.0], [-1.0, -2.0]]) / 3.0
    assert torch.allclose(block, want, atol=1e-6)
    near = AUVTrackingEnv(EnvConfig(obs_near_m=4.0), num_envs=1).reset()["agents", "observation"]
    assert torch.equal(td["agents", "observation"][..., : near.shape[-1]], near)
    one = AUVTrackingEnv(EnvConfig(n_agents=1, obs_mate_velocity=True), num_envs=1)
    assert "mate_velocity" not in one.obs_layout  # no team-mate, no block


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


def test_sorted_obstacles_nearest_first_and_order_invariant():
    """``obs_obstacles_sorted``: with obstacles at 3, 4.5 and 6 m (surface) east of AUV 0 listed
    out of order and one far away (undetected), AUV 0's obstacle entries are the unsorted entries
    taken in increasing surface distance, the undetected one last (zeros); any order of
    ``obstacles_m`` gives the same observation, and the (order-free) scripted tracker acts alike."""
    from uwmarl.envs import HeuristicTracker
    from uwmarl.envs.config import EnvConfig

    x0, y0 = -18.0, 20.5  # AUV 0's start
    obstacles = [[x0 + 8.0, y0], [10.0, -15.0], [x0 + 5.0, y0], [x0 + 6.5, y0]]

    def obs_of(obst, sort):
        cfg = EnvConfig(obstacles_m=obst, obs_near_m=4.0, obs_obstacles_sorted=sort,
                        target_start_m=[0.0, 0.0])
        env = AUVTrackingEnv(cfg, num_envs=1)
        return env, env.reset()["agents", "observation"][0]

    env, plain = obs_of(obstacles, False)
    _, ranked = obs_of(obstacles, True)
    sl, k = env.obs_layout["obstacles"], 4
    entries = plain[0, sl].reshape(k, 4)
    assert entries[:, 0].tolist() == [1.0, 0.0, 1.0, 1.0]  # the far one is not detected
    want = entries[[2, 3, 0, 1]]
    assert torch.allclose(ranked[0, sl].reshape(k, 4), want)
    gaps = ranked[0, sl].reshape(k, 4)[:3, 3] * env.half
    assert torch.allclose(gaps, torch.tensor([3.0, 4.5, 6.0]), atol=1e-5)
    near = env.obs_layout["near"]
    obst_near = slice(near.start + env.n_agents, near.stop)
    assert torch.allclose(ranked[0, obst_near], plain[0, obst_near][[2, 3, 0, 1]])
    outside = torch.ones(plain.shape[-1], dtype=torch.bool)
    outside[sl], outside[obst_near] = False, False
    assert torch.equal(ranked[:, outside], plain[:, outside])  # nothing else moves
    for perm in ([3, 1, 0, 2], [1, 2, 3, 0]):
        _, other = obs_of([obstacles[i] for i in perm], True)
        assert torch.allclose(other, ranked)
    _, other_plain = obs_of([obstacles[i] for i in [3, 1, 0, 2]], False)
    assert not torch.allclose(other_plain, plain)  # unsorted, the order shows
    tracker = HeuristicTracker(env)
    assert torch.allclose(tracker.act(ranked), tracker.act(plain), atol=1e-6)


def test_partial_reset_merge_short_cut_is_torchrls_merge(monkeypatch):
    """Rollouts with many partial resets: the env's merge short-cut (the caller passes the env's
    own last output on) gives the trajectory TorchRL's generic merge gives, entry by entry."""
    from torchrl.envs import EnvBase

    generic_calls = []

    def torchrl_merge(self, td, tdr):
        generic_calls.append(td is not None)
        return EnvBase._reset_proc_data(self, td, tdr)

    def run(short_cut: bool):
        env = AUVTrackingEnv(train_cfg(), num_envs=16, seed=5)
        if not short_cut:
            monkeypatch.setattr(env, "_reset_proc_data",
                                lambda td, tdr: torchrl_merge(env, td, tdr))
        g = torch.Generator().manual_seed(0)

        def policy(td):
            return td.set(("agents", "action"), torch.rand(16, 2, 2, generator=g) * 2 - 1)

        return env.rollout(80, policy, break_when_any_done=False)

    fast = run(True)
    assert not generic_calls
    generic = run(False)
    assert sum(generic_calls) >= 10  # partial resets happened, each merged by TorchRL here
    assert set(fast.keys(True, True)) == set(generic.keys(True, True))
    for key in generic.keys(True, True):
        assert torch.equal(fast.get(key), generic.get(key)), key


def test_partial_reset_keeps_a_callers_own_entries():
    """A caller's tensordict holding its own tensors (not the env's last output) takes TorchRL's
    merge: its values stay in the rows not reset, even where they differ from the env's."""
    env = AUVTrackingEnv(train_cfg(), num_envs=4, seed=3)
    td = env.rollout(3, break_when_any_done=False, auto_reset=False,
                     tensordict=env.reset())[..., -1]["next"].clone()
    td["state"][2] = 7.0
    out = env.reset(td.set("_reset", torch.tensor([[True], [False], [False], [False]])))
    assert torch.equal(out["state"][2], torch.full_like(out["state"][2], 7.0))
    assert not torch.equal(out["state"][0], torch.full_like(out["state"][0], 7.0))
