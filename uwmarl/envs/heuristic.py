"""A scripted tracker: pursuit with obstacle avoidance and spacing, from each AUV's own observation.

Decentralised like the learned actors (it reads only ``("agents", "observation")``), so it is a fair
evaluation baseline. For each AUV, in its body frame:

* attraction towards the broadcast target estimate;
* repulsion (plus a tangential slide) from each *detected* obstacle whose surface is closer than
  ``avoid_m``, and from the site walls;
* repulsion from team-mates closer than ``spacing_m``, so the team spreads around the target, and
  braking behind a close team-mate.

The desired direction gives a heading error ``e``; the yaw moment is ``k_yaw e - k_rate r`` and the
surge force tracks ``v_des = k_speed (d - standoff)`` scaled by ``max(cos e, 0)``, both clipped to
the action box [-1, 1].
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from uwmarl.envs.dynamics import to_body


class HeuristicTracker:
    """Policy-like callable: ``tracker(td)`` writes ``("agents", "action")`` and returns ``td``."""

    def __init__(
        self,
        env,
        *,
        standoff_m: float = 1.0,
        avoid_m: float = 3.0,
        spacing_m: float = 3.0,
        wall_m: float = 3.0,
        k_speed: float = 1.2,
        k_surge: float = 2.0,
        k_yaw: float = 2.0,
        k_rate: float = 1.0,
    ) -> None:
        self.n = env.n_agents
        self.k = env.n_obstacles
        self.layout = env.obs_layout
        self.half = env.half
        self.bounds = env.bounds
        self.site_centre = env.site_centre
        a = env.config.auv
        self.vmax = a.max_speed_mps
        self.wmax = a.max_yaw_rate_rps
        self.standoff, self.avoid, self.spacing, self.wall = standoff_m, avoid_m, spacing_m, wall_m
        self.k_speed, self.k_surge, self.k_yaw, self.k_rate = k_speed, k_surge, k_yaw, k_rate

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        obs = td.get(("agents", "observation"))
        td.set(("agents", "action"), self.act(obs))
        return td

    def act(self, obs: torch.Tensor) -> torch.Tensor:
        """(..., N, D_obs) observation -> (..., N, 2) action in [-1, 1]."""
        h = self.half
        own = obs[..., self.layout["own"]]
        cos_t, sin_t = own[..., 2], own[..., 3]
        u = own[..., 4] * self.vmax
        r = own[..., 6] * self.wmax
        tgt = obs[..., self.layout["target"]]
        rel_t, dist_t = tgt[..., :2] * h, tgt[..., 2] * h
        desired = rel_t / dist_t.unsqueeze(-1).clamp_min(1e-6)

        if self.k:
            ob = obs[..., self.layout["obstacles"]].reshape(*obs.shape[:-1], self.k, 4)
            det, rel_o, gap = ob[..., 0], ob[..., 1:3] * h, ob[..., 3] * h
            away = -rel_o / rel_o.norm(dim=-1, keepdim=True).clamp_min(1e-6)
            w = det * ((self.avoid - gap) / self.avoid).clamp(0.0, 1.0) * 3.0
            tang = torch.stack([-away[..., 1], away[..., 0]], -1)
            side = torch.sign((tang * desired.unsqueeze(-2)).sum(-1, keepdim=True))
            side = torch.where(side == 0, torch.ones_like(side), side)
            desired = desired + (w.unsqueeze(-1) * (away + side * tang)).sum(-2)
        brake = torch.ones_like(dist_t)
        if self.n > 1:
            mates = obs[..., self.layout["teammates"]].reshape(*obs.shape[:-1], self.n - 1, 3)
            rel_m = mates[..., :2] * h
            d_m = rel_m.norm(dim=-1, keepdim=True).clamp_min(1e-6)
            w = ((self.spacing - d_m) / self.spacing).clamp(0.0, 1.0) * 4.0
            desired = desired - (w * rel_m / d_m).sum(-2)
            # slow down behind a close team-mate (ahead = positive body x)
            ahead = (rel_m[..., 0] > 0) & (d_m[..., 0] < self.spacing)
            gap = torch.where(ahead, d_m[..., 0], torch.full_like(d_m[..., 0], self.spacing))
            brake = ((gap.amin(-1) - 1.2) / (self.spacing - 1.2)).clamp(0.0, 1.0)

        # walls: push inwards (earth frame), then rotate into the body frame
        xy = own[..., :2] * h + self.site_centre
        push = ((self.wall - (xy - self.bounds[0])) / self.wall).clamp(0, 1) - (
            (self.wall - (self.bounds[1] - xy)) / self.wall
        ).clamp(0, 1)
        px, py = push[..., 0] * 2.0, push[..., 1] * 2.0
        desired = desired + to_body(torch.stack([px, py], -1), cos_t, sin_t)

        err = torch.atan2(desired[..., 1], desired[..., 0])
        v_des = (self.k_speed * (dist_t - self.standoff)).clamp(0.0, self.vmax)
        v_des = v_des * torch.cos(err).clamp_min(0.0) * brake
        surge = (self.k_surge * (v_des - u)).clamp(-1.0, 1.0)
        yaw = (self.k_yaw * err - self.k_rate * r).clamp(-1.0, 1.0)
        return torch.stack([surge, yaw], -1)
