"""The simulator refuses NaN: seeded fuzzing with saturated, huge, infinite and NaN actions and
degenerate starts; no non-finite value ever leaves ``step`` or ``reset``."""

from __future__ import annotations

import dataclasses
import warnings

import pytest
import torch

from uwmarl.envs import AUVTrackingEnv
from uwmarl.envs.config import EnvConfig
from uwmarl.utils import ConfigError


def _all_finite(td) -> bool:
    """Every float the env wrote is finite (the action the caller set is not the env's)."""
    td = td.exclude(("agents", "action"))
    return all(bool(torch.isfinite(v).all()) for v in td.values(True, True)
               if v.is_floating_point())  # fmt: skip


def _actions(kind: str, shape, g: torch.Generator) -> torch.Tensor:
    u = torch.rand(shape, generator=g) * 2 - 1
    if kind == "saturated":
        return torch.sign(u)
    if kind == "huge":
        return u * 1e30
    if kind == "inf":
        return torch.where(u > 0, torch.inf, -torch.inf)
    if kind == "nan":
        return torch.where(u > 0.3, torch.nan, u)
    return u  # mixed in below


@pytest.mark.parametrize("n", [1, 2, 4, 8])
def test_fuzz_no_nonfinite_value_leaves_the_env(n):
    """2,560 env-steps per N (10,240 in all) under the ``zero`` policy, random starts and the
    paper's fixed starts, targets that respawn, a current and strong random forces."""
    g = torch.Generator().manual_seed(1234 + n)
    base = EnvConfig(n_agents=n, nonfinite_action="zero", capture_reset=True,
                     obs_near_m=4.0)  # fmt: skip
    cfgs = [
        dataclasses.replace(base, random_start=True, start_spacing_m=1.2,
                            target_start_range_m=[0.0, 0.5]),  # fmt: skip  # near-degenerate
        dataclasses.replace(base, auv=dataclasses.replace(
            base.auv, current_mps=[2.9, -2.9], force_noise_std=[1e4, 1e4, 1e4])),
    ]
    kinds = ["saturated", "huge", "inf", "nan"]
    steps = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for cfg in cfgs:
            env = AUVTrackingEnv(cfg, num_envs=16, seed=n)
            td = env.reset()
            assert _all_finite(td)
            for t in range(80):
                td.set(("agents", "action"), _actions(kinds[t % 4], (16, n, 2), g))
                out, td = env.step_and_maybe_reset(td)
                assert _all_finite(out.get("next")), (n, t)
                assert _all_finite(td), (n, t)
                steps += 16
            assert env.nonfinite_actions > 0
    assert steps == 2560


@pytest.mark.slow
def test_fuzz_a_million_env_steps():
    """10^6 env-steps (B = 1024, N = 1, 2, 4, 8) under the same abuse: still nothing non-finite."""
    g = torch.Generator().manual_seed(99)
    steps = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for n in (1, 2, 4, 8):
            cfg = EnvConfig(n_agents=n, nonfinite_action="zero", capture_reset=True,
                            random_start=True, obs_near_m=4.0,
                            auv=dataclasses.replace(EnvConfig().auv, force_noise_std=[1e3] * 3))
            env = AUVTrackingEnv(cfg, num_envs=1024, seed=n)
            td = env.reset()
            for t in range(245):
                td.set(("agents", "action"),
                       _actions(["saturated", "huge", "inf", "nan"][t % 4], (1024, n, 2), g))
                out, td = env.step_and_maybe_reset(td)
                assert _all_finite(out.get("next")) and _all_finite(td), (n, t)
                steps += 1024
    assert steps >= 1_000_000


def test_nonfinite_action_is_an_error_naming_agent_and_env():
    env = AUVTrackingEnv(EnvConfig(), num_envs=3)
    td = env.reset()
    a = torch.zeros(3, 2, 2)
    a[2, 1, 0] = torch.nan
    td.set(("agents", "action"), a)
    with pytest.raises(ConfigError, match=r"agent auv_1 in env 2") as exc:
        env.step(td)
    assert "\n" not in str(exc.value)
    a[2, 1, 0] = torch.inf
    with pytest.raises(ConfigError, match="auv_1 in env 2"):
        env.step(td.set(("agents", "action"), a))


def test_zero_policy_acts_as_zero_and_counts():
    cfg = EnvConfig(nonfinite_action="zero")
    e1, e2 = AUVTrackingEnv(cfg, num_envs=2), AUVTrackingEnv(cfg, num_envs=2)
    t1, t2 = e1.reset(), e2.reset()
    a = torch.full((2, 2, 2), 0.5)
    a_bad = a.clone()
    a_bad[0, 0, 1] = torch.nan
    a_ref = a.clone()
    a_ref[0, 0, 1] = 0.0
    with pytest.warns(UserWarning, match="treated as 0"):
        o1 = e1.step(t1.set(("agents", "action"), a_bad))
    o2 = e2.step(t2.set(("agents", "action"), a_ref))
    assert torch.equal(o1["next", "agents", "observation"], o2["next", "agents", "observation"])
    assert e1.nonfinite_actions == 1


def test_coincident_starts_are_refused():
    with pytest.raises(ConfigError, match=r"env.auv_starts_m\[1\]"):
        AUVTrackingEnv(EnvConfig(auv_starts_m=[[0.0, 0.0], [0.5, 0.0]]))
