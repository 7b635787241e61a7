"""Small builders shared by the env tests."""

from __future__ import annotations

from dataclasses import replace

import pytest

from uwmarl.envs import AUVTrackingEnv, EnvConfig
from uwmarl.envs.config import TargetConfig


def make(num_envs: int = 2, seed: int = 0, **overrides) -> AUVTrackingEnv:
    """An env from the default (Table I) config with top-level overrides."""
    return AUVTrackingEnv(replace(EnvConfig(), **overrides), num_envs=num_envs, seed=seed)


def train_cfg(**overrides) -> EnvConfig:
    """Training mode: random starts, random-waypoint target, capture respawn."""
    base = dict(
        random_start=True, capture_reset=True, target=TargetConfig(motion="random_waypoints")
    )
    base.update(overrides)
    return replace(EnvConfig(), **base)


@pytest.fixture
def paper_env() -> AUVTrackingEnv:
    return make(num_envs=2)


class Const:
    """A policy that always writes the same ``("agents", "action")``."""

    def __init__(self, action) -> None:
        self.action = action

    def __call__(self, td):
        return td.set(
            ("agents", "action"), self.action.expand(*td.batch_size, *self.action.shape[-2:])
        )
