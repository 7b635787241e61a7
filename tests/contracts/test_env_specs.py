"""The TorchRL contract: specs, keys, partial resets, truncation vs termination, captures."""

from __future__ import annotations

import pytest
import torch
from tensordict import TensorDict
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


def test_info_keys_present():
    env = make(num_envs=2)
    td = env.rollout(3)
    for key in ("dist_target", "min_dist_obstacle", "min_dist_teammate", "detections", "pose"):
        assert ("next", "agents", "info", key) in td.keys(True)
    for key in ("lambda2", "captures", "localization_error", "target_position", "target_estimate"):
        assert ("next", "info", key) in td.keys(True)
    assert td["next", "info", "localization_error"].abs().max().item() == 0.0  # truth source


def test_sacloss_sees_matching_shapes():
    # SACLoss reads reward and done at the agent level: their shapes must match
    env = make(num_envs=4, n_agents=2)
    td = env.rollout(3)
    nxt = td["next"]
    assert nxt["agents", "reward"].shape == nxt["agents", "done"].shape
    assert torch.equal(nxt["agents", "done"], nxt["done"].unsqueeze(-2).expand(4, 3, 2, 1))
    assert isinstance(td, TensorDict)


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
