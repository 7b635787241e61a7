"""Learning sanity (slow): a short MASAC run clearly beats the random policy."""

from __future__ import annotations

import pytest
import torch

from tests.rl.conftest import quick, train_kwargs
from uwmarl.envs import AUVTrackingEnv
from uwmarl.rl.evaluate import RandomPolicy, eval_env_config, run_episodes
from uwmarl.rl.train import train


@pytest.mark.slow
def test_short_masac_run_beats_random(tmp_path):
    torch.set_num_threads(1)
    cfg = quick("env.random_start=true", "env.max_steps=200", "env.reward.exploration_scale=200",
                "algorithm.hidden=128", "algorithm.updates_per_frame=0.1",
                "algorithm.batch_size=128", "algorithm.buffer_size=20000",
                "algorithm.warmup_frames=1000", "train.epochs=8", "train.num_envs=8",
                "train.steps_per_epoch=200", "train.steps_per_batch=50", "train.eval_every=8",
                "eval.episodes=8")  # fmt: skip
    kw = train_kwargs(cfg, tmp_path)
    row = train(**kw)
    env = AUVTrackingEnv(eval_env_config(kw["env_cfg"], n_agents=2), num_envs=8)
    rand, _ = run_episodes(env, RandomPolicy(2, seed=0), horizon=200, seed=kw["eval_seed"])
    # the random policy crashes or leaves the site in most episodes and never tracks
    assert row["eval/team_reward"] > 1.5 * rand["team_reward"], (row, rand)
    assert row["eval/collisions"] < rand["collisions"]
