"""Learning sanity (slow): a short SAC-family run clearly beats the random policy."""

from __future__ import annotations

import pytest
import torch

from tests.helpers import compose, train_kwargs
from uwmarl.envs import AUVTrackingEnv
from uwmarl.rl.evaluate import RandomPolicy, eval_env_config, run_episodes
from uwmarl.rl.train import train


@pytest.mark.slow
def test_short_run_learns_to_reach_the_target(tmp_path):
    """One AUV, open water, a static target 5-15 m away: ~1.5k updates learn to reach and hold it
    (the random policy never gets there)."""
    torch.set_num_threads(1)
    cfg = compose("algorithm=masac", "algorithm.n_agents=1", "env.random_start=true",
                "env.obstacles_m=[]", "env.target.motion=static", "env.max_steps=150",
                "env.reward.variant=indicator", "env.reward.exploration_scale=200",
                "algorithm.reward_scale=0.01",
                "algorithm.hidden=128", "algorithm.updates_per_frame=0.1",
                "algorithm.batch_size=128", "algorithm.buffer_size=20000",
                "algorithm.warmup_frames=1000", "train.epochs=10", "train.num_envs=8",
                "train.steps_per_epoch=150", "train.steps_per_batch=50", "train.eval_every=10",
                "eval.episodes=8")  # fmt: skip
    kw = train_kwargs(cfg, tmp_path)
    row = train(**kw)
    env = AUVTrackingEnv(eval_env_config(kw["env_cfg"], n_agents=1), num_envs=8)
    rand, _ = run_episodes(env, RandomPolicy(1, seed=0), horizon=150, seed=kw["eval_seed"])
    assert row["eval/track_ratio"] > 0.3 > rand["track_ratio"] + 0.2, (row, rand)
    assert row["eval/team_reward"] > 1.2 * rand["team_reward"], (row, rand)
