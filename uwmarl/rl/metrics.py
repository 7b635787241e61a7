"""Episode metrics from env transitions: per-episode sums, then flat means.

Per step (from the env's ``("next", ...)`` entries, B envs, N AUVs): reward (B, N), distance of
each AUV to the target (B, N) in m, nearest obstacle / team-mate (B, N) in m, lambda_2 (B,),
captures so far (B,). :class:`EpisodeStats` accumulates them per env and closes an episode on
``done``; :func:`summarise` turns closed episodes into the logged means:

* ``team_reward``: return summed over AUVs; ``agent_reward``: its mean over AUVs (per-AUV return);
* ``track_ratio``: fraction of the horizon with at least one AUV within the target distance
  (``track_ratio_all``: every AUV); after a termination the remaining steps count as not tracked;
* ``mean_distance_m``: nearest AUV's distance to the target, averaged over the episode's steps;
* ``time_to_contact_s``: first step with an AUV within the target distance, times dt (episodes
  without contact are left out; ``contact_rate`` is their complement);
* ``collisions``: contacts with an obstacle or a team-mate (hull radius) per episode, split
  into ``obstacle_contacts`` and ``mate_contacts`` (a step with both counts in each);
* ``exits``: terminations without a contact per episode (an AUV left the site);
* ``connected``: fraction of steps with lambda_2 > 0 (eqs 11-13: the link graph is connected;
  0 for N = 1); ``lambda2``: its mean algebraic connectivity (eq 24's r_C);
* ``captures``: target arrivals per episode; ``episode_steps``: mean length.

:func:`ci95` gives the 95 % confidence half-width (Student t over episodes) of each of them.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from tensordict import TensorDictBase

from uwmarl.utils.stats import mean_ci

_SUMS = ("team", "within_any", "within_all", "dist", "connected", "lambda2", "collisions",
         "obstacle_contacts", "mate_contacts", "exits", "steps")


class EpisodeStats:
    """Running per-env sums for B envs x N agents; closed episodes collect in ``rows``."""

    def __init__(self, b: int, n: int, *, target_distance_m: float, radius_m: float,
                 dt_s: float, horizon: int | None = None) -> None:  # fmt: skip
        self.b, self.n = b, n
        self.l_max, self.radius, self.dt, self.horizon = target_distance_m, radius_m, dt_s, horizon
        self.rows: list[dict[str, float]] = []
        self._zero()

    def _zero(self, mask: torch.Tensor | None = None) -> None:
        b, n = self.b, self.n
        if mask is None:
            self.s = {k: torch.zeros(b) for k in _SUMS}
            self.s["agent"] = torch.zeros(b, n)
            self.s["first_contact"] = torch.full((b,), -1.0)
            self.s["captures"] = torch.zeros(b)
            return
        for k, v in self.s.items():
            v[mask] = -1.0 if k == "first_contact" else 0.0

    def step(self, td: TensorDictBase, alive: torch.Tensor | None = None) -> None:
        """Add one step: ``td`` is a (B,) slice of a collector / rollout batch."""
        nxt = td.get("next")
        rew = nxt.get(("agents", "reward")).reshape(self.b, self.n)
        info = nxt.get(("agents", "info"))
        d = info.get("dist_target").reshape(self.b, self.n)
        hit_obstacle = info.get("min_dist_obstacle").reshape(self.b, self.n) <= self.radius
        hit_mate = info.get("min_dist_teammate").reshape(self.b, self.n) <= 2 * self.radius
        collided = hit_obstacle | hit_mate
        lam2 = nxt.get(("info", "lambda2")).reshape(self.b)
        # a termination without a contact is an AUV leaving the site (env.terminate_on_exit)
        exited = nxt.get("terminated").reshape(self.b) & ~collided.any(-1)
        caps = nxt.get(("info", "captures")).reshape(self.b).float()
        done = nxt.get("done").reshape(self.b)
        live = torch.ones(self.b, dtype=torch.bool) if alive is None else alive
        w = live.float()
        s = self.s
        within = d <= self.l_max
        s["agent"] += rew * w[:, None]
        s["team"] += rew.sum(-1) * w
        s["within_any"] += within.any(-1).float() * w
        s["within_all"] += within.all(-1).float() * w
        s["dist"] += d.min(-1).values * w
        s["connected"] += (lam2 > 1e-6).float() * w
        s["lambda2"] += lam2 * w
        s["collisions"] += collided.any(-1).float() * w
        s["obstacle_contacts"] += hit_obstacle.any(-1).float() * w
        s["mate_contacts"] += hit_mate.any(-1).float() * w
        s["exits"] += exited.float() * w
        s["steps"] += w
        s["captures"] = torch.where(live, caps, s["captures"])
        new_contact = live & within.any(-1) & (s["first_contact"] < 0)
        s["first_contact"] = torch.where(new_contact, s["steps"], s["first_contact"])
        closing = done & live
        if bool(closing.any()):
            self._close(closing)

    def _close(self, mask: torch.Tensor) -> None:
        s = self.s
        for i in mask.nonzero().squeeze(-1).tolist():
            steps = float(s["steps"][i])
            if steps == 0:
                continue
            denom = float(self.horizon) if self.horizon else steps
            fc = float(s["first_contact"][i])
            self.rows.append({
                "team_reward": float(s["team"][i]),
                "agent_reward": float(s["agent"][i].mean()),
                **{f"agent_reward_{j}": float(s["agent"][i, j]) for j in range(self.n)},
                "track_ratio": float(s["within_any"][i]) / denom,
                "track_ratio_all": float(s["within_all"][i]) / denom,
                "mean_distance_m": float(s["dist"][i]) / steps,
                "time_to_contact_s": fc * self.dt if fc > 0 else math.nan,
                "collisions": float(s["collisions"][i]),
                "obstacle_contacts": float(s["obstacle_contacts"][i]),
                "mate_contacts": float(s["mate_contacts"][i]),
                "exits": float(s["exits"][i]),
                "connected": float(s["connected"][i]) / steps,
                "lambda2": float(s["lambda2"][i]) / steps,
                "captures": float(s["captures"][i]),
                "episode_steps": steps,
            })  # fmt: skip
        self._zero(mask)

    def add_batch(self, batch: TensorDictBase) -> None:
        """A collector batch (B, T), on any device: every step in order (summed on the CPU)."""
        batch = batch.cpu()
        for t in range(batch.shape[1]):
            self.step(batch[:, t])

    def close_all(self) -> None:
        """Close the running episodes (end of an epoch or of an evaluation)."""
        self._close(self.s["steps"] > 0)


def summarise(rows: list[dict[str, float]]) -> dict[str, float]:
    """Mean of every metric over episodes (NaN entries skipped) plus ``episodes`` and
    ``contact_rate``. Empty input gives an empty dict."""
    if not rows:
        return {}
    out: dict[str, float] = {"episodes": float(len(rows))}
    for k in rows[0]:
        vals = [r[k] for r in rows if not math.isnan(r[k])]
        out[k] = sum(vals) / len(vals) if vals else math.nan
    out["contact_rate"] = sum(not math.isnan(r["time_to_contact_s"]) for r in rows) / len(rows)
    return out


def ci95(rows: list[dict[str, float]]) -> dict[str, float]:
    """``<metric>_ci95``: the 95 % CI half-width of each :func:`summarise` mean over the episodes
    (NaN entries skipped; NaN with fewer than two values)."""
    out: dict[str, float] = {}
    for k in rows[0] if rows else ():
        vals = np.array([r[k] for r in rows if not math.isnan(r[k])], dtype=float)
        if vals.size < 2:
            out[f"{k}_ci95"] = math.nan
        else:  # identical episodes give exactly 0, not a rounding residue
            out[f"{k}_ci95"] = 0.0 if np.ptp(vals) == 0 else float(mean_ci(vals)[1])
    return out
