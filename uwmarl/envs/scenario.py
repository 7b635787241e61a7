"""Site geometry and start sampling (Table I). Pure, batched; positions (x, y) in m.

The site is the rectangle ``bounds = [[x_min, y_min], [x_max, y_max]]`` (2, 2); obstacles are discs
(``centres`` (K, 2), ``radii`` (K,)). Random draws take an explicit ``torch.Generator`` and sample a
fixed number of candidates per environment, keeping the first valid one (or the best one when none
is valid), so no Python loop over environments is needed and the draw count never depends on data.
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import Tensor

from uwmarl.envs.dynamics import to_earth


def obstacle_distance(pos: Tensor, centres: Tensor, radii: Tensor) -> Tensor:
    """Distance from points to obstacle surfaces (negative inside): (..., 2) -> (..., K) in m."""
    return (pos.unsqueeze(-2) - centres).square().sum(-1).sqrt() - radii


def pairwise_distance(pos: Tensor) -> Tensor:
    """Centre distances between agents: (..., N, 2) -> (..., N, N) in m (0 on the diagonal)."""
    diff = pos.unsqueeze(-2) - pos.unsqueeze(-3)
    return diff.square().sum(-1).sqrt()


def site_bounds(site_m, *, dtype=torch.float32, device=None) -> Tensor:
    """[x_min, x_max, y_min, y_max] -> bounds (2, 2) = [[x_min, y_min], [x_max, y_max]]."""
    x0, x1, y0, y1 = (float(v) for v in site_m)
    return torch.tensor([[x0, y0], [x1, y1]], dtype=dtype, device=device)


def wall_distance(pos: Tensor, bounds: Tensor) -> Tensor:
    """Distance to the nearest site boundary (negative outside): (..., 2), (2, 2) -> (...)."""
    return torch.minimum(pos - bounds[0], bounds[1] - pos).amin(-1)


def inside_site(pos: Tensor, bounds: Tensor) -> Tensor:
    """Whether points are inside the (closed) site: (..., 2) -> bool (...)."""
    return wall_distance(pos, bounds) >= 0


def clearance(pos: Tensor, bounds: Tensor, centres: Tensor, radii: Tensor) -> Tensor:
    """Free distance to the nearest obstacle surface or wall: (..., 2) -> (...) in m."""
    walls = wall_distance(pos, bounds)
    if centres.shape[0] == 0:
        return walls
    return torch.minimum(walls, obstacle_distance(pos, centres, radii).amin(-1))


def pick_candidate(candidates: Tensor, score: Tensor) -> Tensor:
    """Per row, the first candidate with ``score >= 0``, else the one with the largest score.

    candidates (B, M, *E), score (B, M) -> (B, *E).
    """
    valid = score >= 0
    first = valid.to(torch.int8).argmax(-1)
    best = score.argmax(-1)
    idx = torch.where(valid.any(-1), first, best)
    gather = idx.view(-1, 1, *([1] * (candidates.dim() - 2))).expand(-1, 1, *candidates.shape[2:])
    return candidates.gather(1, gather).squeeze(1)


def uniform_points(n: int, m: int, bounds: Tensor, generator: torch.Generator) -> Tensor:
    """(n, m, 2) points uniform in the site."""
    u = torch.rand(n, m, 2, generator=generator, device=bounds.device, dtype=bounds.dtype)
    return bounds[0] + u * (bounds[1] - bounds[0])


def sample_free_points(
    n: int,
    bounds: Tensor,
    centres: Tensor,
    radii: Tensor,
    min_clearance: float,
    generator: torch.Generator,
    *,
    away_from: Tensor | None = None,
    min_dist: float = 0.0,
    n_candidates: int = 32,
) -> Tensor:
    """(n, 2) points with ``clearance >= min_clearance`` and, if ``away_from`` (n, P, 2) is given,
    at least ``min_dist`` from each of those points."""
    cand = uniform_points(n, n_candidates, bounds, generator)
    score = clearance(cand, bounds, centres, radii) - min_clearance
    if away_from is not None and away_from.shape[-2] > 0:
        d = (cand.unsqueeze(-2) - away_from.unsqueeze(1)).square().sum(-1).sqrt().amin(-1)
        score = torch.minimum(score, d - min_dist)
    return pick_candidate(cand, score)


def ring_offsets(n: int, spacing_m: float, *, dtype=torch.float32, device=None) -> Tensor:
    """(n, 2) offsets of n agents equally spaced on a circle, neighbours ``spacing_m`` apart."""
    if n == 1:
        return torch.zeros(1, 2, dtype=dtype, device=device)
    radius = spacing_m / (2.0 * math.sin(math.pi / n))
    ang = torch.arange(n, dtype=dtype, device=device) * (2 * math.pi / n)
    return radius * torch.stack([torch.cos(ang), torch.sin(ang)], -1)


def sample_random_starts(
    n_envs: int,
    n_agents: int,
    bounds: Tensor,
    centres: Tensor,
    radii: Tensor,
    min_clearance: float,
    spacing_m: float,
    target_range_m: tuple[float, float],
    generator: torch.Generator,
    *,
    n_candidates: int = 32,
) -> tuple[Tensor, Tensor, Tensor]:
    """Training-mode starts: a start point O, the AUVs on a randomly rotated ring around O (all with
    clearance), a random heading each, and the target at a random distance in ``target_range_m``
    from O (with clearance).

    Returns ``auv_xy`` (B, N, 2) m, ``heading`` (B, N) rad, ``target_xy`` (B, 2) m.
    """
    dev, dt = bounds.device, bounds.dtype
    m = n_candidates
    origin = uniform_points(n_envs, m, bounds, generator)  # (B, M, 2)
    rot = torch.rand(n_envs, m, generator=generator, device=dev, dtype=dt) * (2 * math.pi)
    off = ring_offsets(n_agents, spacing_m, dtype=dt, device=dev)  # (N, 2)
    rotated = to_earth(off, torch.cos(rot)[..., None], torch.sin(rot)[..., None])  # (B, M, N, 2)
    auv = origin.unsqueeze(-2) + rotated  # (B, M, N, 2)
    score = (clearance(auv, bounds, centres, radii) - min_clearance).amin(-1)
    auv_xy = pick_candidate(auv, score)
    o = auv_xy.mean(-2)  # (B, 2)

    lo, hi = target_range_m
    rr = lo + (hi - lo) * torch.rand(n_envs, m, generator=generator, device=dev, dtype=dt)
    aa = torch.rand(n_envs, m, generator=generator, device=dev, dtype=dt) * (2 * math.pi)
    tcand = o.unsqueeze(1) + rr[..., None] * torch.stack([torch.cos(aa), torch.sin(aa)], -1)
    tscore = clearance(tcand, bounds, centres, radii) - min_clearance
    dmin = (tcand.unsqueeze(-2) - auv_xy.unsqueeze(1)).norm(dim=-1).amin(-1)
    tscore = torch.minimum(tscore, dmin - lo)
    target_xy = pick_candidate(tcand, tscore)

    heading = (
        torch.rand(n_envs, n_agents, generator=generator, device=dev, dtype=dt) * 2 - 1
    ) * math.pi
    return auv_xy, heading, target_xy


# ----------------------------------------------------------------------------- obstacle layouts


def layout_margin_m(radius_m: float, site_m, min_gap_m: float) -> float | None:
    """Centre margin to the walls for layouts with ``min_gap_m`` surface gaps, or ``None`` when
    the site has no room for one obstacle."""
    x0, x1, y0, y1 = (float(v) for v in site_m)
    margin = float(radius_m) + float(min_gap_m)
    return None if x1 - x0 <= 2 * margin or y1 - y0 <= 2 * margin else margin


def draw_layout(rng, k: int, radius_m: float, site_m, min_gap_m: float):
    """One candidate layout of ``k`` discs of ``radius_m`` from a ``numpy.random.Generator``:
    (k, 2) centres uniform inside the site ``min_gap_m`` + radius from the walls, or ``None`` when
    two surfaces are closer than ``min_gap_m`` (the caller draws again). The draw order (k x, then
    k y) is part of the contract: seeded layouts are reproducible across versions."""
    x0, x1, y0, y1 = (float(v) for v in site_m)
    margin = layout_margin_m(radius_m, site_m, min_gap_m)
    c = np.stack([rng.uniform(x0 + margin, x1 - margin, k),
                  rng.uniform(y0 + margin, y1 - margin, k)], -1)  # fmt: skip
    if k > 1:
        gaps = np.linalg.norm(c[:, None] - c[None], axis=-1) + np.eye(k) * 1e9
        if gaps.min() < 2 * radius_m + min_gap_m:
            return None
    return c


def random_layout(rng, k: int, radius_m: float, site_m, min_gap_m: float,
                  max_tries: int = 100_000) -> list[list[float]] | None:
    """The first valid :func:`draw_layout` (centres rounded to mm), or ``None`` after
    ``max_tries`` draws."""
    for _ in range(max_tries):
        c = draw_layout(rng, k, radius_m, site_m, min_gap_m)
        if c is not None:
            return rounded_layout(c)
    return None


def rounded_layout(centres) -> list[list[float]]:
    """(K, 2) centres as a config value: a list of [x, y] rounded to the millimetre."""
    return [[round(float(x), 3), round(float(y), 3)] for x, y in centres]
