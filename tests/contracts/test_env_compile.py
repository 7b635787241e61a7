"""``env.compile=true``: the compiled step kernels give the eager env's rollout to float32
rounding (same seed, same actions, resets included), and the eager path is untouched."""

from __future__ import annotations

import shutil

import pytest
import torch

from uwmarl.envs import AUVTrackingEnv
from uwmarl.envs.config import AUVConfig, EnvConfig, RewardConfig, TargetConfig

pytestmark = pytest.mark.skipif(shutil.which("g++") is None and shutil.which("cc") is None,
                                reason="torch.compile on CPU needs a C++ compiler")  # fmt: skip


def _rollout(compile: bool, steps: int = 60):
    cfg = EnvConfig(random_start=True, capture_reset=True, obs_near_m=4.0, compile=compile,
                    target=TargetConfig(motion="random_waypoints"),
                    auv=AUVConfig(force_noise_std=[5.0, 5.0, 2.0], current_mps=[0.1, -0.05]),
                    reward=RewardConfig(variant="indicator", termination_penalty=1e4))  # fmt: skip
    env = AUVTrackingEnv(cfg, num_envs=32, seed=5)
    g = torch.Generator().manual_seed(0)
    td, rows = env.reset(), []
    for _ in range(steps):
        td.set(("agents", "action"), torch.rand(32, 2, 2, generator=g) * 2 - 1)
        out, td = env.step_and_maybe_reset(td)
        nxt = out["next"]
        rows.append((nxt["agents", "observation"].clone(), nxt["state"].clone(),
                     nxt["agents", "reward"].clone(), nxt["done"].clone()))
    return rows, env


def test_compiled_step_equals_eager_to_float_rounding():
    eager, env_e = _rollout(False)
    compiled, env_c = _rollout(True)
    assert env_c._kernels.compiled and not env_e._kernels.compiled
    n_done = 0
    for (oe, se, re, de), (oc, sc, rc, dc) in zip(eager, compiled, strict=True):
        assert torch.equal(de, dc)  # the same terminations and resets
        n_done += int(de.sum())
        torch.testing.assert_close(oc, oe, rtol=1e-5, atol=1e-5)
        torch.testing.assert_close(sc, se, rtol=1e-5, atol=1e-5)
        torch.testing.assert_close(rc, re, rtol=1e-5, atol=1e-3)  # rewards are O(1e3)
    assert n_done > 0  # resets were exercised
