"""How the target moves (registry ``TARGET_MOTIONS``).

All motions keep the target inside the site and steer it around obstacles, at a constant speed
below the AUVs':

* ``static``: does not move.
* ``scripted``: loops through a fixed list of waypoints.
* ``random_waypoints``: heads to a random free point, draws a new one on arrival.
* ``evasive``: flees the nearest AUV when it comes within ``flee_radius_m``, else wanders like
  ``random_waypoints``.

Motion state is a dict of tensors: ``pos`` (B, 2) m, ``vel`` (B, 2) m/s, ``goal`` (B, 2) m and
``wp`` (B,) long (scripted waypoint index).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from uwmarl.envs.scenario import sample_free_points

# ----------------------------------------------------------------------------- steering


def steer(
    pos: Tensor,
    desired: Tensor,
    bounds: Tensor,
    centres: Tensor,
    radii: Tensor,
    avoid_distance_m: float,
) -> Tensor:
    """Unit heading (B, 2) from a desired direction (B, 2), bent around obstacles and walls.

    Within ``avoid_distance_m`` of an obstacle surface a repulsive and a tangential push (on the
    side the desired direction already points to) are added, growing linearly as the gap closes;
    walls push inwards the same way.
    """
    out = desired
    if centres.shape[0]:
        rel = pos.unsqueeze(-2) - centres  # (B, K, 2)
        dist = rel.norm(dim=-1, keepdim=True).clamp_min(1e-6)
        away = rel / dist
        w = (2.0 - (dist - radii.unsqueeze(-1)) * (2.0 / avoid_distance_m)).clamp(0.0, 2.0)
        tang = torch.stack([-away[..., 1], away[..., 0]], -1)  # away rotated by +90 degrees
        ahead = (tang * desired.unsqueeze(-2)).sum(-1, keepdim=True) >= 0
        out = out + (w * (away + torch.where(ahead, tang, -tang))).sum(-2)
    k = 2.0 / avoid_distance_m
    push_lo = (2.0 - (pos - bounds[0]) * k).clamp(0.0, 2.0)
    push_hi = (2.0 - (bounds[1] - pos) * k).clamp(0.0, 2.0)
    out = out + (push_lo - push_hi)
    return out / out.norm(dim=-1, keepdim=True).clamp_min(1e-6)


def _unit(v: Tensor) -> Tensor:
    return v / v.norm(dim=-1, keepdim=True).clamp_min(1e-6)


# ----------------------------------------------------------------------------- motion models


@dataclass
class Arena:
    """Static geometry the target moves in (tensors on the env's device)."""

    bounds: Tensor
    """(2, 2) [[x_min, y_min], [x_max, y_max]] in m."""
    centres: Tensor
    """(K, 2) obstacle centres in m."""
    radii: Tensor
    """(K,) obstacle radii in m."""


class TargetMotion:
    """Base motion model. Subclasses implement :meth:`desired` (a direction)."""

    def __init__(
        self,
        arena: Arena,
        *,
        speed_mps: float,
        dt_s: float,
        avoid_distance_m: float,
        clearance_m: float,
        waypoints_m: Tensor | None = None,
        flee_radius_m: float = 8.0,
        flee_fraction: float = 1.0,
    ) -> None:
        self.arena = arena
        self.speed = speed_mps
        self.dt = dt_s
        self.avoid = avoid_distance_m
        self.clearance = clearance_m
        self.waypoints = waypoints_m
        self.flee_radius = flee_radius_m
        self.flee_fraction = flee_fraction

    def reset(self, state: dict[str, Tensor], generator: torch.Generator) -> dict[str, Tensor]:
        """New motion state for freshly placed targets (``state["pos"]`` set by the caller)."""
        state = dict(state)
        state["vel"] = torch.zeros_like(state["pos"])
        state["goal"] = self._new_goal(state["pos"], generator)
        state["wp"] = torch.zeros(
            state["pos"].shape[0], dtype=torch.long, device=state["pos"].device
        )
        return state

    def _new_goal(self, pos: Tensor, generator: torch.Generator) -> Tensor:
        a = self.arena
        return sample_free_points(
            pos.shape[0], a.bounds, a.centres, a.radii, self.clearance, generator
        )

    def desired(self, state: dict[str, Tensor], auv_xy: Tensor) -> Tensor:
        """Desired direction (B, 2) before obstacle avoidance."""
        return _unit(state["goal"] - state["pos"])

    def step(
        self, state: dict[str, Tensor], auv_xy: Tensor, generator: torch.Generator, *,
        steer=steer,
    ) -> dict[str, Tensor]:
        """Advance by dt. ``auv_xy`` (B, N, 2) m (used by ``evasive``); ``steer`` replaces
        :func:`steer` (the env's compiled kernel)."""
        a = self.arena
        heading = steer(
            state["pos"], self.desired(state, auv_xy), a.bounds, a.centres, a.radii, self.avoid
        )
        vel = self.speed * heading
        pos = state["pos"] + self.dt * vel
        margin = 0.25
        pos = torch.maximum(torch.minimum(pos, a.bounds[1] - margin), a.bounds[0] + margin)
        new = dict(state, pos=pos, vel=vel)
        return self._advance_goal(new, generator)

    def _advance_goal(
        self, state: dict[str, Tensor], generator: torch.Generator
    ) -> dict[str, Tensor]:
        arrived = (state["goal"] - state["pos"]).norm(dim=-1) < max(self.speed * self.dt, 0.5)
        idx = arrived.nonzero().squeeze(-1)
        if idx.numel():
            goal = self._new_goal(state["pos"][idx], generator)
            state["goal"] = state["goal"].index_copy(0, idx, goal)
        return state


class StaticMotion(TargetMotion):
    """The target stays where it was placed."""

    def step(self, state, auv_xy, generator, *, steer=steer):
        return dict(state, vel=torch.zeros_like(state["vel"]))


class ScriptedMotion(TargetMotion):
    """Loop through ``waypoints_m`` (W, 2) in order, from the first one not at the start."""

    def reset(self, state, generator):
        state = dict(state)
        pos = state["pos"]
        wps = self.waypoints
        at_first = (pos - wps[0]).norm(dim=-1) < 0.5
        wp = at_first.long() % wps.shape[0]
        state.update(vel=torch.zeros_like(pos), wp=wp, goal=wps[wp])
        return state

    def _advance_goal(self, state, generator):
        arrived = (state["goal"] - state["pos"]).norm(dim=-1) < max(self.speed * self.dt, 0.5)
        wp = torch.where(arrived, (state["wp"] + 1) % self.waypoints.shape[0], state["wp"])
        state["wp"] = wp
        state["goal"] = self.waypoints[wp]
        return state


class RandomWaypointMotion(TargetMotion):
    """Head to a random free point; draw a new one on arrival."""


class EvasiveMotion(TargetMotion):
    """Flee the nearest AUV within ``flee_radius_m`` (walls and obstacles avoided), else wander.

    With ``flee_fraction`` < 1 only the first ``round(flee_fraction * B)`` rows of the batch flee;
    the others always wander (a fixed split: a row's behaviour never changes)."""

    def desired(self, state, auv_xy):
        rel = state["pos"].unsqueeze(-2) - auv_xy  # (B, N, 2)
        dist = rel.norm(dim=-1)
        near = dist.argmin(-1, keepdim=True)
        away = rel.gather(-2, near.unsqueeze(-1).expand(-1, 1, 2)).squeeze(-2)
        flee = dist.gather(-1, near) < self.flee_radius  # (B, 1), a fresh tensor
        flee[round(self.flee_fraction * flee.shape[0]):] = False  # the rows that only wander
        wander = _unit(state["goal"] - state["pos"])
        return torch.where(flee, _unit(away), wander)


TARGET_MOTIONS: dict[str, type[TargetMotion]] = {
    "static": StaticMotion,
    "scripted": ScriptedMotion,
    "random_waypoints": RandomWaypointMotion,
    "evasive": EvasiveMotion,
}


def register_motion(name: str, cls: type[TargetMotion]) -> None:
    """Add a motion model under ``name`` (selectable as ``env.target.motion=<name>``)."""
    TARGET_MOTIONS[name] = cls


__all__ = ["TARGET_MOTIONS", "Arena", "TargetMotion", "register_motion", "steer"]
