"""The env's spec tree, built in one declarative place.

Spec tree (B envs, N agents, K obstacles; ``D_obs = 10 + 3 (N-1) + 4 K`` (``+ N + K`` with the
near-field block),
``D_state = 7 N + 6 + 3 K``)::

    observation_spec  Composite(B)
      agents          Composite(B, N)
        observation   float32 (B, N, D_obs)   local, partial, normalised (layout: ``obs_layout``)
        info          Composite(B, N)
          dist_target        float32 (B, N, 1)  m, true distance to the target
          min_dist_obstacle  float32 (B, N, 1)  m, to the nearest obstacle surface
          min_dist_teammate  float32 (B, N, 1)  m, centre distance (site diagonal when N = 1)
          detections         int64   (B, N, 1)  obstacles detected by the sonar (eq 6)
          pose               float32 (B, N, 3)  (x m, y m, heading rad)
      state           float32 (B, D_state)    global state for centralised critics
      info            Composite(B)
        lambda2             float32 (B, 1)  algebraic connectivity (eq 24's r_C)
        captures            int64   (B, 1)  captures so far in the episode (one per arrival)
        localization_error  float32 (B, 1)  m, |estimate - truth|
        target_position     float32 (B, 2)  m, true
        target_estimate     float32 (B, 2)  m, what the AUVs were told
    action_spec       agents.action  float32 (B, N, 2) in [-1, 1]: (surge force, yaw moment) / max
                      (``action_mode=residual``: a correction to the scripted tracker's action)
    reward_spec       agents.reward  float32 (B, N, 1)
    done_spec         done, terminated, truncated         bool (B, 1)
                      agents.{done, terminated, truncated} bool (B, N, 1)  (copies of the root)
"""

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
