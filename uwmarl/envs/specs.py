"""The env's spec tree (documented in :mod:`uwmarl.envs.env`), built in one declarative place."""

from __future__ import annotations

import torch
from torchrl.data import Bounded, Categorical, Composite, Unbounded


def make_specs(b: int, n: int, *, obs_dim: int, state_dim: int, device) -> dict:
    """Observation, action, reward and done specs of B = ``b`` envs with N = ``n`` AUVs."""
    dev = device
    f32 = torch.float32

    def unb(*shape, dtype=f32):
        return Unbounded(shape=shape, dtype=dtype, device=dev)

    def flag(*shape):
        return Categorical(n=2, shape=shape, dtype=torch.bool, device=dev)

    agent_info = Composite(
        dist_target=unb(b, n, 1),
        min_dist_obstacle=unb(b, n, 1),
        min_dist_teammate=unb(b, n, 1),
        detections=unb(b, n, 1, dtype=torch.int64),
        pose=unb(b, n, 3),
        shape=(b, n),
        device=dev,
    )
    observation_spec = Composite(
        agents=Composite(
            observation=unb(b, n, obs_dim), info=agent_info, shape=(b, n), device=dev
        ),
        state=unb(b, state_dim),
        info=Composite(
            lambda2=unb(b, 1),
            captures=unb(b, 1, dtype=torch.int64),
            localization_error=unb(b, 1),
            target_position=unb(b, 2),
            target_estimate=unb(b, 2),
            shape=(b,),
            device=dev,
        ),
        shape=(b,),
        device=dev,
    )
    action_spec = Composite(
        agents=Composite(
            action=Bounded(-1.0, 1.0, shape=(b, n, 2), dtype=f32, device=dev),
            shape=(b, n),
            device=dev,
        ),
        shape=(b,),
        device=dev,
    )
    reward_spec = Composite(
        agents=Composite(reward=unb(b, n, 1), shape=(b, n), device=dev), shape=(b,), device=dev
    )
    done_spec = Composite(
        done=flag(b, 1),
        terminated=flag(b, 1),
        truncated=flag(b, 1),
        agents=Composite(
            done=flag(b, n, 1),
            terminated=flag(b, n, 1),
            truncated=flag(b, n, 1),
            shape=(b, n),
            device=dev,
        ),
        shape=(b,),
        device=dev,
    )
    return {"observation_spec": observation_spec, "action_spec": action_spec,
            "reward_spec": reward_spec, "done_spec": done_spec}  # fmt: skip
