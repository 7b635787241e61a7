"""Reward terms of Sec III-B (eqs 21-25). Pure, batched; distances in m.

``paper`` variant, as written:

* eq 21 ``r_A = -500 ceil(l_safe / min l)``: for any ``min l >= l_safe`` the ratio is in (0, 1] and
  the ceil is 1, so r_A is a constant -500 per step far from everything; inside the safe distance it
  steps to -1000, -1500, ... .
* eq 22 ``r_T = 1000 ceil(l_max / l_T)``: a constant +1000 per step far from the target, 2000 inside
  the target distance, more as l_T -> 0.

Both ceil terms blow up as l -> 0, so the ratio is capped at ``max_ratio``. Two variants remove
the constant offsets (``VARIANTS``): ``indicator`` keeps only whether the distance is inside,
``r_A = -500 [min l < l_safe]`` and ``r_T = 1000 [l_T <= l_max]``; ``offset_free`` keeps the
ceil's steps and subtracts the far-field 1, ``r_A = -500 (ceil(l_safe / min l) - 1)`` and
``r_T = 1000 (ceil(l_max / l_T) - 1)``: 0 outside, the same as ``indicator`` just inside, and
graded closer in (eqs 21-22 less their values far from everything).
Eq 23 rewards approach (+2), penalises retreat (-2) and gives 0 when the distance is unchanged (the
paper leaves that case open). Eq 24 is the shared ``r_C = lambda_2``; eq 25 the weighted sum.
"""

from __future__ import annotations

import torch
from torch import Tensor

EXPLORATION_MODES = ("sign", "progress")


def _capped_ceil_ratio(limit_m: float, dist_m: Tensor, max_ratio: float) -> Tensor:
    """ceil(limit / dist) with the ratio capped at ``max_ratio`` (dist -> 0 stays finite)."""
    ratio = limit_m / dist_m.clamp_min(limit_m / max_ratio)
    return torch.ceil(ratio.clamp(max=max_ratio))


def _inside(limit_m: float, dist_m: Tensor, inclusive: bool) -> Tensor:
    return ((dist_m <= limit_m) if inclusive else (dist_m < limit_m)).to(dist_m.dtype)


#: the magnitude of eqs 21-22 per unit of their scale, by ``reward.variant``:
#: ``(limit, dist, max_ratio, inclusive) -> magnitude`` (``inclusive``: the limit itself counts
#: as inside); each computes only what it needs (the env step calls one per term)
VARIANTS = {
    "paper": lambda limit, d, cap, incl: _capped_ceil_ratio(limit, d, cap),
    "indicator": lambda limit, d, cap, incl: _inside(limit, d, incl),
    "offset_free": lambda limit, d, cap, incl: _capped_ceil_ratio(limit, d, cap) - 1.0,
}


def collision_reward(
    min_dist_m: Tensor,
    safe_distance_m: float,
    *,
    scale: float = 500.0,
    max_ratio: float = 10.0,
    variant: str = "paper",
) -> Tensor:
    """Eq 21. ``min_dist_m`` (...): distance of each AUV to its nearest obstacle / team-mate (m)."""
    return -scale * VARIANTS[variant](safe_distance_m, min_dist_m, max_ratio, False)


def tracking_reward(
    target_dist_m: Tensor,
    target_distance_m: float,
    *,
    scale: float = 1000.0,
    max_ratio: float = 10.0,
    variant: str = "paper",
) -> Tensor:
    """Eq 22. ``target_dist_m`` (...): distance of each AUV to the target (m)."""
    return scale * VARIANTS[variant](target_distance_m, target_dist_m, max_ratio, True)


def exploration_reward(
    prev_dist_m: Tensor,
    dist_m: Tensor,
    *,
    scale: float = 2.0,
    mode: str = "sign",
    full_step_m: float = 1.0,
) -> Tensor:
    """Eq 23. ``sign`` (as written): +scale when the AUV got closer to the target, -scale when it
    moved away, else 0. ``progress``: the same sign, proportional to the distance gained,
    ``scale * clip((prev - dist) / full_step_m, -1, 1)``; with ``full_step_m`` the distance covered
    in one step at full speed it equals eq 23 at full speed and is 0 at rest. It is a potential
    difference (-scale * dist / full_step_m), so it shapes without changing which policy is optimal
    (Ng et al. 1999, in the undiscounted limit), and a jitter of a few cm is worth a few cm."""
    if mode == "progress":
        return scale * ((prev_dist_m - dist_m) / full_step_m).clamp(-1.0, 1.0)
    return scale * torch.sign(prev_dist_m - dist_m)


def proximity_penalty(gap_m: Tensor, margin_m: float, *, scale: float) -> Tensor:
    """A graded proximity term (beyond the paper, off by default): ``-scale * clip(1 - gap /
    margin, 0, 1)`` for a gap in m: the hull-to-hull gap to the nearest team-mate
    (``mate_margin_m``; the penalty starts ``margin_m`` before the safe distance of eq 21), the
    hull's gap to the nearest site wall (``wall_margin_m``) or to the nearest obstacle's surface
    (``obstacle_margin_m``); ``-scale`` at contact."""
    return -scale * (1.0 - gap_m / margin_m).clamp(0.0, 1.0)


def total_reward(
    r_a: Tensor,
    r_t: Tensor,
    r_e: Tensor,
    r_c: Tensor,
    *,
    eps_a: float,
    eps_t: float,
    eps_e: float,
    eps_c: float,
    team: bool = False,
) -> Tensor:
    """Eq 25 per agent. r_a, r_t, r_e: (..., N); r_c = lambda_2 (eq 24): (...,), shared.

    Returns (..., N): ``eps_A r_A + eps_T r_T + eps_E r_E + eps_C r_C``; with ``team`` the per-agent
    part is replaced by its mean over the agents, so every AUV gets the same reward.
    """
    own = eps_a * r_a + eps_t * r_t + eps_e * r_e
    if team:
        own = own.mean(-1, keepdim=True).expand_as(own)
    return own + eps_c * r_c.unsqueeze(-1)


def step_reward(geo: dict, prev_dist_m: Tensor, ended: Tensor, rc, *, safe_distance_m: float,
                target_distance_m: float, radius_m: float, full_step_m: float) -> Tensor:
    """Eq 25 per AUV (B, N, 1) from eqs 21-24 for one env step: ``geo`` the step's geometry
    (:func:`uwmarl.envs.observation.geometry`), ``prev_dist_m`` (B, N) the target distances
    before it, ``ended`` (B, N) the AUVs whose contact or exit ends the episode, ``rc`` the
    :class:`~uwmarl.envs.config.RewardConfig` (with the optional graded team-mate, wall and
    obstacle penalties and the optional termination penalty)."""
    d_tgt = geo["d_tgt"]
    r_a = collision_reward(torch.minimum(geo["min_obs"], geo["min_mate"]), safe_distance_m,
                           scale=rc.collision_scale, max_ratio=rc.max_ratio,
                           variant=rc.variant)  # fmt: skip
    if rc.mate_margin_m > 0 and d_tgt.shape[-1] > 1:
        r_a = r_a + proximity_penalty(geo["min_mate"] - 2 * radius_m, rc.mate_margin_m,
                                      scale=rc.collision_scale)  # fmt: skip
    if rc.wall_margin_m > 0:
        r_a = r_a + proximity_penalty(geo["min_wall"] - radius_m, rc.wall_margin_m,
                                      scale=rc.collision_scale)  # fmt: skip
    if rc.obstacle_margin_m > 0:  # min_obs is centre to surface (the site diagonal if none)
        r_a = r_a + proximity_penalty(geo["min_obs"] - radius_m, rc.obstacle_margin_m,
                                      scale=rc.collision_scale)  # fmt: skip
    if rc.termination_penalty > 0:
        r_a = r_a - rc.termination_penalty * ended.to(r_a.dtype)
    r_t = tracking_reward(d_tgt, target_distance_m, scale=rc.tracking_scale,
                          max_ratio=rc.max_ratio, variant=rc.variant)  # fmt: skip
    r_e = exploration_reward(prev_dist_m, d_tgt, scale=rc.exploration_scale,
                             mode=rc.exploration_mode, full_step_m=full_step_m)  # fmt: skip
    rew = total_reward(r_a, r_t, r_e, geo["lambda2"], eps_a=rc.eps_a, eps_t=rc.eps_t,
                       eps_e=rc.eps_e, eps_c=rc.eps_c, team=rc.team)  # fmt: skip
    return (rc.scale * rew).unsqueeze(-1)
