"""Gradient-based inversion (eqs 15, 17) and the Cramer-Rao bound on the target position.

Both work on the real data vector ``d`` of Sec II-D: the real parts of all field components of all
sensors followed by their imaginary parts, ``(..., D)`` with ``D = 2 * R * 3``. A *forward*
callable maps target positions ``xy`` float64 ``(..., 2)`` m to the complex field
``(..., R, 3)`` V/m (e.g. a :class:`uwmarl.physics.FieldTable` with the moment and heading bound),
and must be differentiable with respect to ``xy``.

Noise model for the bound: eq 16 as :func:`uwmarl.physics.add_noise` applies it gives each real
datum ``t_i`` an independent error ``|t_i| * eta * r`` with ``r ~ U[-1, 1]`` (variance
``(eta t_i)^2 / 3``), plus an optional floor ``floor * r'``. A datum that is exactly zero would
then be noise-free and carry unbounded information, so the bound, like the eq 17 weights, puts
a magnitude floor of ``REL_FLOOR`` times the sample's largest datum under the relative term (the
bound then still scales exactly with ``eta``). The CRLB uses the Gaussian of that variance: a
uniform error has no Fisher information in the strict sense (its support moves with the
parameter), so this is the bound for Gaussian noise of equal variance, the usual convention.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable

import torch

from uwmarl.physics import data_vector, data_weights

Forward = Callable[[torch.Tensor], torch.Tensor]


#: Magnitude floor of the relative noise / eq 17 weights, as a fraction of the sample's largest
#: datum: 1e-6 keeps every datum that the field's dynamic range across a 4 km site makes useful.
REL_FLOOR = 1e-6


def noise_std(d: torch.Tensor, *, eta: float, floor_v_per_m: float) -> torch.Tensor:
    """Standard deviation ``(..., D)`` of each real datum of clean data ``d`` under eq 16."""
    mag = torch.maximum(d.abs(), REL_FLOOR * d.abs().amax(-1, keepdim=True))
    return ((mag * eta) ** 2 / 3.0 + floor_v_per_m**2 / 3.0).sqrt()


def jacobian_xy(forward: Forward, xy: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Data ``d(xy)`` ``(B, D)`` and its Jacobian ``dd/dxy`` ``(B, D, 2)``.

    A forward with a ``field_and_jacobian(xy)`` method (a :class:`uwmarl.physics.FieldTable`,
    :class:`BoundForward`, :class:`DipoleBasis`) gives the derivative in closed form, in one
    pass; any other differentiable forward by forward-mode AD, two dual passes (one per
    coordinate), the same derivative to rounding at many times the cost.
    """
    closed = getattr(forward, "field_and_jacobian", None)
    if closed is not None:
        field, d_field = closed(xy)  # (..., R, 3), (..., R, 3, 2)
        return data_vector(field), data_vector(d_field.movedim(-1, -3)).movedim(-2, -1)
    import torch.autograd.forward_ad as fwad

    cols = []
    d = None
    for j in range(2):
        tangent = torch.zeros_like(xy)
        tangent[..., j] = 1.0
        with fwad.dual_level():
            dual = fwad.make_dual(xy, tangent)
            out = data_vector(forward(dual))
            primal, tan = fwad.unpack_dual(out)
        d = primal
        cols.append(tan)
    return d, torch.stack(cols, dim=-1)


def crlb_rmse(
    forward: Forward, xy: torch.Tensor, *, eta: float, floor_v_per_m: float
) -> torch.Tensor:
    """Cramer-Rao bound on the position RMSE ``(B,)`` m at true positions ``xy`` ``(B, 2)``.

    ``sqrt(trace(F^-1))`` with the Fisher information ``F = J^T Sigma^-1 J`` (2 x 2) of the
    unbiased estimate of (x, y) from one noisy snapshot. Scales linearly with ``eta`` when the
    floor is 0. Infinite where ``F`` is singular (e.g. ``eta = 0`` gives 0, no noise no bound).
    """
    with torch.no_grad():
        d, jac = jacobian_xy(forward, xy)
    return position_bound(d, jac, eta=eta, floor_v_per_m=floor_v_per_m)


def position_bound(d: torch.Tensor, jac: torch.Tensor, *, eta: float,
                   floor_v_per_m: float) -> torch.Tensor:
    """``sqrt(trace)`` of the position block (the first two parameters) of the inverse Fisher
    information ``F = J^T Sigma^-1 J`` for clean data ``d`` ``(B, D)`` and its Jacobian ``jac``
    ``(B, D, P)`` over (x, y, nuisances...), under the eq 16 noise of :func:`noise_std`."""
    std = noise_std(d, eta=eta, floor_v_per_m=floor_v_per_m)
    jw = jac / std.clamp_min(1e-300).unsqueeze(-1)
    cov = torch.linalg.inv(jw.transpose(-1, -2) @ jw)
    return cov[:, :2, :2].diagonal(dim1=-2, dim2=-1).sum(-1).clamp_min(0).sqrt()


def weights(d: torch.Tensor, *, rel_err: float, floor_v_per_m: float) -> torch.Tensor:
    """Eq 17 diagonal weights ``1 / (|d_i| r_i + eta_m)`` for real data ``(..., D)``.

    ``eta_m`` is per sample: the instrument floor, or ``REL_FLOOR`` times the sample's largest
    datum times ``r_i`` if that is larger (the field spans decades between samples, so one
    constant cannot be a lower bound for all). Same as :func:`uwmarl.physics.data_weights` with a
    per-sample floor (which it calls).
    """
    eta_m = (REL_FLOOR * rel_err * d.abs().amax(-1, keepdim=True)).clamp_min(floor_v_per_m)
    return data_weights(d, rel_err, eta_m)


def log_amp(v: torch.Tensor) -> torch.Tensor:
    """Real data ``(..., D)`` -> ``(..., D/2)`` log field amplitudes ln|E_c| (floored like the
    weights): the smooth, wide-basin misfit used to pick Levenberg-Marquardt starts."""
    half = v.shape[-1] // 2
    amp = torch.hypot(v[..., :half], v[..., half:])
    return torch.log(torch.maximum(amp, REL_FLOOR * amp.amax(-1, keepdim=True)))


def invert(
    forward: Forward,
    d_obs: torch.Tensor,
    w: torch.Tensor,
    *,
    site_m: tuple[float, float, float, float],
    n_grid: int = 40,
    n_starts: int = 8,
    iters: int = 40,
    chunk: int = 64,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Minimise eq 15 ``phi = ||W (d - F(x, y))||^2`` over the target position.

    Multi-start Levenberg-Marquardt (Gauss-Newton with adaptive damping) on the weighted
    residuals: a log-amplitude misfit is evaluated on an ``n_grid x n_grid`` grid of starts
    across the site, the ``n_starts`` best start LM on eq 15, and the lowest final ``phi`` wins.
    Positions are kept inside the site. ``d_obs`` / ``w``: ``(B, D)``; ``forward`` maps
    ``(B, S, 2)`` -> ``(B, S, R, 3)`` (one sample per leading index, e.g. a table with
    per-sample moment ``(B, 1)``).
    Returns the estimates ``(B, 2)`` m and their misfit ``(B,)``.
    """
    x0, x1, y0, y1 = site_m
    lo = torch.tensor([x0, y0], dtype=torch.float64)
    hi = torch.tensor([x1, y1], dtype=torch.float64)
    gx = x0 + (torch.arange(n_grid, dtype=torch.float64) + 0.5) * (x1 - x0) / n_grid
    gy = y0 + (torch.arange(n_grid, dtype=torch.float64) + 0.5) * (y1 - y0) / n_grid
    starts = torch.stack(torch.meshgrid(gx, gy, indexing="ij"), dim=-1).reshape(-1, 2)
    b = d_obs.shape[0]

    la_obs = log_amp(d_obs)[:, None]

    def coarse(xy: torch.Tensor) -> torch.Tensor:
        # Start selection on log-amplitudes: eq 15 with eq 17 weights is bounded far from the
        # data (F -> 0 gives residuals ~ 1/eta) but huge a little off the target, so on a coarse
        # grid it prefers distant starts; ln|E| misfit is smooth with a wide basin.
        return (la_obs - log_amp(data_vector(forward(xy)))).square().sum(-1)

    with torch.no_grad():  # coarse misfit at every start, a block of starts at a time
        scores = torch.cat(
            [coarse(blk.expand(b, -1, -1)) for blk in starts.split(chunk)], dim=-1
        )
        best = scores.topk(min(n_starts, starts.shape[0]), dim=-1, largest=False).indices
    xy = starts[best]  # (B, k, 2)
    xy, cur = levenberg_marquardt(forward, d_obs, w, xy, iters=iters, lo=lo, hi=hi)
    pick = cur.argmin(dim=-1)
    ar = torch.arange(b)
    return xy[ar, pick], cur[ar, pick]


def damped_gauss_newton(theta: torch.Tensor, phi: Callable, residuals: Callable, *,
                        iters: int, project: Callable) -> tuple[torch.Tensor, torch.Tensor]:
    """``iters`` Levenberg-Marquardt steps on ``phi(theta) = ||r(theta)||^2`` for a batch of
    parameter vectors ``theta`` ``(..., P)``: ``residuals(theta)`` gives ``r`` ``(..., D)`` and
    ``dr/dtheta`` ``(..., D, P)``; a step is kept only if it lowers ``phi`` (the damping then
    shrinks, else grows); ``project`` maps a trial back into the feasible set. Returns the final
    ``theta`` and ``phi``."""
    cur = phi(theta).detach()
    lam = torch.full(cur.shape, 1e-3, dtype=torch.float64)
    for _ in range(iters):
        r, jr = residuals(theta)
        jtj = jr.transpose(-1, -2) @ jr
        g = (jr.transpose(-1, -2) @ r.unsqueeze(-1)).squeeze(-1)
        damp = lam[..., None, None] * torch.diag_embed(jtj.diagonal(dim1=-2, dim2=-1) + 1e-30)
        step = -torch.linalg.solve(jtj + damp, g.unsqueeze(-1)).squeeze(-1)
        trial = project(theta + step)
        with torch.no_grad():
            new = phi(trial)
        ok = new < cur
        theta = torch.where(ok[..., None], trial, theta).detach()
        cur = torch.where(ok, new, cur)
        lam = torch.where(ok, lam / 3.0, lam * 4.0).clamp(1e-9, 1e9)
    return theta, cur


def levenberg_marquardt(forward: Forward, d_obs: torch.Tensor, w: torch.Tensor, xy: torch.Tensor,
                        *, iters: int, lo: torch.Tensor,
                        hi: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """``iters`` damped Gauss-Newton steps on eq 15 over the position from the starts ``xy``
    ``(B, k, 2)``, all in one batch, positions kept in the box ``[lo, hi]``. Returns the final
    ``(B, k, 2)`` and ``phi`` ``(B, k)``."""

    def phi(p: torch.Tensor) -> torch.Tensor:  # (B, S, 2) -> (B, S)
        r = w[:, None] * (d_obs[:, None] - data_vector(forward(p)))
        return r.square().sum(-1)

    def residuals(p: torch.Tensor):
        pred, jac = jacobian_xy(forward, p)  # (B, k, D), (B, k, D, 2)
        return w[:, None] * (d_obs[:, None] - pred), -w[:, None, :, None] * jac

    return damped_gauss_newton(xy, phi, residuals, iters=iters,
                               project=lambda p: torch.maximum(torch.minimum(p, hi), lo))


# ------------------------------------------------------------- unknown heading and moment

#: A *basis* forward maps positions ``(..., 2)`` m to the fields of a unit x-directed and a unit
#: y-directed dipole at them, ``(..., 2, R, 3)``: a horizontal dipole of moment m and heading h
#: is ``q_x E_x + q_y E_y`` with ``q = m (cos h, sin h)`` A*m (eq 14 is linear in the moment
#: vector), so heading and moment enter the data linearly.
BasisForward = Callable[[torch.Tensor], torch.Tensor]


class DipoleBasis:
    """The :data:`BasisForward` of a :class:`uwmarl.physics.FieldTable` (or any
    ``table(xy, moment=, heading=)``): the unit x- and y-directed dipoles, stacked on axis -3;
    ``field_and_jacobian`` when the table has it."""

    def __init__(self, table) -> None:
        self.table = table
        if hasattr(table, "field_and_jacobian"):
            self.field_and_jacobian = self._field_and_jacobian

    def _units(self, xy: torch.Tensor):
        one = torch.ones(xy.shape[:-1], dtype=torch.float64)
        return one, ((0.0 * one), (0.5 * math.pi * one))

    def __call__(self, xy: torch.Tensor) -> torch.Tensor:
        one, headings = self._units(xy)
        return torch.stack([self.table(xy, moment=one, heading=h) for h in headings], -3)

    def _field_and_jacobian(self, xy: torch.Tensor):
        one, headings = self._units(xy)
        pairs = [self.table.field_and_jacobian(xy, moment=one, heading=h) for h in headings]
        return (torch.stack([f for f, _ in pairs], -3),
                torch.stack([j for _, j in pairs], -4))  # fmt: skip


def best_dipole(a: torch.Tensor, d_obs: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
    """Weighted linear least squares for the moment vector: ``argmin_q ||w (d - A q)||^2``,
    ``a`` ``(..., D, 2)``, ``d_obs`` / ``w`` broadcastable ``(..., D)`` -> ``q`` ``(..., 2)``."""
    aw = a * w[..., None]
    ata = aw.transpose(-1, -2) @ aw
    atb = (aw.transpose(-1, -2) @ (w * d_obs).unsqueeze(-1)).squeeze(-1)
    eye = torch.eye(2, dtype=a.dtype)
    return torch.linalg.solve(ata + 1e-30 * eye, atb)


def _basis_and_jacobian(basis: BasisForward, xy: torch.Tensor):
    """``A`` ``(..., D, 2)`` (data of the two unit dipoles) and ``dA/dxy`` ``(..., D, 2, 2)``
    (last axis: x, y)."""
    a, jac = jacobian_xy(basis, xy)  # (..., 2, D), (..., 2, D, 2)
    return a.transpose(-1, -2), jac.permute(*range(jac.ndim - 3), -2, -3, -1)


def _varpro(a: torch.Tensor, da: torch.Tensor, dw: torch.Tensor, ww: torch.Tensor):
    """Residual and Jacobian of eq 15 with the moment vector eliminated (variable projection,
    Kaufman's Jacobian): ``a`` ``(..., D, 2)`` the unit-dipole data, ``da`` ``(..., D, 2, P)``
    their derivatives in the P nonlinear parameters. Returns ``r (..., D)``, ``dr (..., D, P)``."""
    q = best_dipole(a, dw, ww)
    r = ww * (dw - (a @ q.unsqueeze(-1)).squeeze(-1))
    m = ww[..., None] * (da * q[..., None, :, None]).sum(-2)  # W dA/dtheta q  (..., D, P)
    bw = ww[..., None] * a  # W A
    proj = bw @ torch.linalg.solve(bw.transpose(-1, -2) @ bw + 1e-300 * torch.eye(
        2, dtype=a.dtype), bw.transpose(-1, -2) @ m)
    return r, -(m - proj)


def _projected_misfit(a: torch.Tensor, dw: torch.Tensor, ww: torch.Tensor) -> torch.Tensor:
    """Eq 15 misfit at the moment vector of least misfit, for unit-dipole data ``a``."""
    q = best_dipole(a, dw, ww)
    return (ww * (dw - (a @ q.unsqueeze(-1)).squeeze(-1))).square().sum(-1)


def _moment_heading(a: torch.Tensor, d_obs: torch.Tensor, w: torch.Tensor):
    """Moment (B,) and heading (B,) of least misfit for unit-dipole data ``a`` ``(B, D, 2)``."""
    with torch.no_grad():
        q = best_dipole(a, d_obs, w)
    return q.norm(dim=-1), torch.atan2(q[:, 1], q[:, 0])


def refine_dipole(basis: BasisForward, d_obs: torch.Tensor, w: torch.Tensor, xy0: torch.Tensor,
                  *, site_m: tuple[float, float, float, float], iters: int = 8,
                  local_grid: tuple[int, float, int] | None = None):
    """:func:`refine` with the heading and the moment unknown: Levenberg-Marquardt on eq 15 over
    the position, with the moment vector q = m (cos h, sin h) eliminated by weighted linear least
    squares at every position (variable projection: the data are linear in q).
    The earth model bound into ``basis`` (water depth, conductivities, source depth) is assumed
    known. Starts as in :func:`refine`; the local scan ranks its points by the eq 15 misfit at
    their best moment vector (cheap here: one linear solve per point). Returns ``(xy (B, 2) m,
    moment (B,) A*m, heading (B,) rad, misfit (B,))``."""
    x0, x1, y0, y1 = site_m
    lo = torch.tensor([x0, y0], dtype=torch.float64)
    hi = torch.tensor([x1, y1], dtype=torch.float64)
    dw, ww = d_obs[:, None], w[:, None]

    def phi(xy):
        return _projected_misfit(data_vector(basis(xy)).transpose(-1, -2), dw, ww)

    start = xy0.to(torch.float64)
    start = start if start.ndim == 3 else start[:, None]
    if local_grid is not None:
        cand, keep = _scan_points(start, local_grid, lo, hi)
        with torch.no_grad():
            best = phi(cand).topk(keep, dim=-1, largest=False).indices
        start = torch.cat([start, cand.gather(1, best[..., None].expand(-1, -1, 2))], 1)
    start = torch.maximum(torch.minimum(start, hi), lo)

    def residuals(xy):
        return _varpro(*_basis_and_jacobian(basis, xy), dw, ww)

    xy, cur = damped_gauss_newton(start, phi, residuals, iters=iters,
                                  project=lambda p: torch.maximum(torch.minimum(p, hi), lo))
    pick = cur.argmin(dim=-1)
    ar = torch.arange(xy.shape[0])
    xy, cur = xy[ar, pick], cur[ar, pick]
    m, h = _moment_heading(data_vector(basis(xy)).transpose(-1, -2), d_obs, w)
    return xy, m, h, cur


class EarthGrid:
    """Unit-dipole bases (:class:`DipoleBasis`) on a tensor grid of P earth parameters (e.g. ln
    seabed conductivity, water depth, source depth), each on uniform nodes (at least 3),
    everything else of the earth fixed. Between nodes the data are the tensor-product quadratic
    Lagrange interpolation of the 3^P nodes around a centre node ``c`` (each index
    1 <= c_k <= M_k - 2), valid on ``[s_{c-1}, s_{c+1}]`` along every axis.

    ``make_table(values)`` builds the field table of one node from ``{name: value}``;
    ``axes`` maps each parameter's name to its nodes."""

    def __init__(self, make_table: Callable[[dict[str, float]], object],
                 axes: dict[str, torch.Tensor]) -> None:
        self.names = list(axes)
        self.nodes = [torch.as_tensor(v, dtype=torch.float64) for v in axes.values()]
        self.steps = []
        for name, v in zip(self.names, self.nodes):
            if v.numel() < 3:
                raise ValueError(f"earth parameter {name}: at least 3 nodes are needed")
            step = float(v[1] - v[0])
            if step <= 0 or not torch.allclose(v.diff(), torch.full_like(v[1:], step)):
                raise ValueError(f"earth parameter {name}: the nodes must be uniform, rising")
            self.steps.append(step)
        self.shape = tuple(v.numel() for v in self.nodes)
        self.index = list(itertools.product(*(range(m) for m in self.shape)))
        self.bases = {i: DipoleBasis(make_table({n: float(v[k]) for n, v, k in
                                                 zip(self.names, self.nodes, i)}))
                      for i in self.index}  # fmt: skip
        self._offsets = list(itertools.product((-1, 0, 1), repeat=len(self.names)))

    def _lagrange(self, s: torch.Tensor, k: int, c: int):
        """Weights ``(..., 3)`` of nodes c - 1, c, c + 1 of axis k at ``s`` and their slopes."""
        u = (s - self.nodes[k][c]) / self.steps[k]
        weights = torch.stack([u * (u - 1) / 2, 1 - u * u, u * (u + 1) / 2], -1)
        slopes = torch.stack([u - 0.5, -2 * u, u + 0.5], -1) / self.steps[k]
        return weights, slopes

    def basis_and_jacobian(self, theta: torch.Tensor, c: tuple[int, ...]):
        """``theta`` ``(..., 2 + P)`` = (x, y, s_1..s_P) -> unit-dipole data ``(..., D, 2)`` and
        their derivatives in theta ``(..., D, 2, 2 + P)``."""
        xy, p = theta[..., :2], len(self.names)
        lag = [self._lagrange(theta[..., 2 + k], k, c[k]) for k in range(p)]
        a = da = 0.0
        for off in self._offsets:
            ai, dai = _basis_and_jacobian(self.bases[tuple(ck + o for ck, o in zip(c, off))], xy)
            lw = [lag[k][0][..., o + 1] for k, o in enumerate(off)]
            weight = math.prod(lw)
            cols = [weight[..., None, None, None] * dai]
            for k, o in enumerate(off):  # d/ds_k: the slope on axis k, the weights elsewhere
                slope = lag[k][1][..., o + 1] * math.prod(lw[:k] + lw[k + 1:])
                cols.append((slope[..., None, None] * ai).unsqueeze(-1))
            a = a + weight[..., None, None] * ai
            da = da + torch.cat(cols, -1)
        return a, da


def refine_earth(grid: EarthGrid, d_obs: torch.Tensor, w: torch.Tensor, xy0: torch.Tensor, *,
                 site_m: tuple[float, float, float, float], iters: int = 20,
                 profile_iters: int = 8, local_grid: tuple[int, float, int] | None = None):
    """:func:`refine_dipole` with ``grid``'s earth parameters unknown too: a profile (the dipole
    refinement from ``xy0`` at every node, ``profile_iters`` steps; least misfit wins), then
    Levenberg-Marquardt over (x, y, s_1..s_P) from the best node, the moment vector eliminated
    as before and the data interpolated between the 3^P nodes around it (along each axis the
    parabola through the profile's misfits gives the start). The polish is kept only where it
    lowers the misfit. Returns ``(xy (B, 2), moment (B,), heading (B,), s (B, P), misfit
    (B,))``."""
    x0, x1, y0, y1 = site_m
    fits = [refine_dipole(grid.bases[i], d_obs, w, xy0, site_m=site_m, iters=profile_iters,
                          local_grid=local_grid) for i in grid.index]  # fmt: skip
    phis = torch.stack([f[3] for f in fits]).reshape(*grid.shape, -1)  # (M_1..M_P, B)
    flat = phis.reshape(-1, phis.shape[-1]).argmin(0)
    b, p = flat.numel(), len(grid.names)
    ar = torch.arange(b)
    best = torch.stack(torch.unravel_index(flat, grid.shape), -1)  # (B, P)
    xy = torch.stack([f[0] for f in fits])[flat, ar]
    cur = phis.reshape(-1, b)[flat, ar]
    s = torch.stack([grid.nodes[k][best[:, k]] for k in range(p)], -1)
    centre = torch.stack([best[:, k].clamp(1, grid.shape[k] - 2) for k in range(p)], -1)
    groups = {c: (centre == torch.tensor(c)).all(-1).nonzero().squeeze(-1)
              for c in sorted({tuple(c.tolist()) for c in centre})}  # centre node -> samples
    for c, idx in groups.items():
        at = [best[idx, j] for j in range(p)]
        s0 = []
        for k in range(p):  # the parabola through the misfits along axis k, at the best node
            pm, p0, pp = (phis[(*at[:k], torch.full_like(at[k], c[k] + o), *at[k + 1:], idx)]
                          for o in (-1, 0, 1))  # fmt: skip
            curv = pm - 2 * p0 + pp
            t = torch.where(curv > 0, (pm - pp) / (2 * curv.clamp_min(1e-300)),
                            (best[idx, k] - c[k]).to(torch.float64))  # fmt: skip
            s0.append(grid.nodes[k][c[k]] + t.clamp(-1.0, 1.0) * grid.steps[k])
        theta0 = torch.cat([xy[idx], torch.stack(s0, -1)], -1)[:, None]  # (b, 1, 2 + P)
        lo = torch.tensor([x0, y0, *(float(grid.nodes[k][c[k] - 1]) for k in range(p))],
                          dtype=torch.float64)  # fmt: skip
        hi = torch.tensor([x1, y1, *(float(grid.nodes[k][c[k] + 1]) for k in range(p))],
                          dtype=torch.float64)  # fmt: skip
        dw, ww = d_obs[idx, None], w[idx, None]

        def phi(th, c=c, dw=dw, ww=ww):
            return _projected_misfit(grid.basis_and_jacobian(th, c)[0], dw, ww)

        def residuals(th, c=c, dw=dw, ww=ww):
            return _varpro(*grid.basis_and_jacobian(th, c), dw, ww)

        theta0 = torch.maximum(torch.minimum(theta0, hi), lo)
        theta, phi_c = damped_gauss_newton(
            theta0, phi, residuals, iters=iters,
            project=lambda q, lo=lo, hi=hi: torch.maximum(torch.minimum(q, hi), lo))
        better = phi_c[:, 0] < cur[idx]
        xy[idx] = torch.where(better[:, None], theta[:, 0, :2], xy[idx])
        s[idx] = torch.where(better[:, None], theta[:, 0, 2:], s[idx])
        cur[idx] = torch.where(better, phi_c[:, 0], cur[idx])
    a = torch.empty(b, d_obs.shape[-1], 2, dtype=torch.float64)
    for c, idx in groups.items():
        a[idx] = grid.basis_and_jacobian(torch.cat([xy[idx], s[idx]], -1), c)[0]
    m, h = _moment_heading(a, d_obs, w)
    return xy, m, h, s, cur


def crlb_rmse_dipole(basis: BasisForward, xy: torch.Tensor, moment: torch.Tensor,
                     heading: torch.Tensor, *, eta: float, floor_v_per_m: float) -> torch.Tensor:
    """Cramer-Rao bound on the position RMSE ``(B,)`` m with the heading and the moment unknown:
    the position block of the inverse Fisher information over (x, y, q_x, q_y) at the true
    values (same noise model as :func:`crlb_rmse`, which it equals when the moment vector is
    known). Always >= the known-dipole bound."""
    d, jac, _ = _dipole_jacobian(basis, xy, moment, heading)
    return position_bound(d, jac, eta=eta, floor_v_per_m=floor_v_per_m)


def _dipole_jacobian(basis: BasisForward, xy: torch.Tensor, moment: torch.Tensor,
                     heading: torch.Tensor):
    """Clean data ``(B, D)``, their Jacobian over (x, y, q_x, q_y) ``(B, D, 4)`` and the moment
    vector q ``(B, 2)`` of dipoles of ``moment`` and ``heading`` at ``xy``."""
    with torch.no_grad():
        a, da = _basis_and_jacobian(basis, xy)  # (B, D, 2), (B, D, 2, 2)
        q = torch.stack([moment * torch.cos(heading), moment * torch.sin(heading)], -1)
        d = (a @ q.unsqueeze(-1)).squeeze(-1)
        return d, torch.cat([(da * q[:, None, :, None]).sum(-2), a], -1), q


def crlb_rmse_earth(make_table: Callable[[dict], object], earth: dict[str, float],
                    steps: dict[str, float], xy: torch.Tensor, moment: torch.Tensor,
                    heading: torch.Tensor, *, eta: float, floor_v_per_m: float) -> torch.Tensor:
    """Cramer-Rao bound on the position RMSE ``(B,)`` m with the heading, the moment and the
    earth parameters ``earth`` (e.g. source depth, water depth, log seabed conductivity) all
    unknown: the position block of the inverse Fisher information over (x, y, q_x, q_y, e_1 ..
    e_m) at the true values. ``make_table(e)`` builds the forward table of the earth ``e`` (a
    dict like ``earth``); the data's derivative in each ``e_j`` is a central difference over
    ``e_j +- steps[j]`` (the table is rebuilt for each), the others in closed form. Always >=
    :func:`crlb_rmse_dipole` at the same values (same noise model)."""
    d, jac, q = _dipole_jacobian(DipoleBasis(make_table(earth)), xy, moment, heading)
    cols = [jac]
    with torch.no_grad():
        for key, h in steps.items():
            fields = [data_vector(DipoleBasis(make_table({**earth, key: earth[key] + sgn * h}))(
                xy)).transpose(-1, -2) for sgn in (1.0, -1.0)]  # fmt: skip
            cols.append(((fields[0] - fields[1]) / (2 * h)) @ q.unsqueeze(-1))
    return position_bound(d, torch.cat(cols, -1), eta=eta, floor_v_per_m=floor_v_per_m)


def _scan_points(start: torch.Tensor, local_grid: tuple[int, float, int], lo: torch.Tensor,
                 hi: torch.Tensor) -> tuple[torch.Tensor, int]:
    """The ``n x n`` scan points of half-width ``half_m`` around each sample's first start
    (``(B, n*n, 2)``, inside the box) and how many of them to keep, from ``(n, half_m, keep)``."""
    n, half_m, keep = local_grid
    u = torch.linspace(-half_m, half_m, n, dtype=torch.float64)
    offsets = torch.stack(torch.meshgrid(u, u, indexing="ij"), -1).reshape(-1, 2)
    return torch.maximum(torch.minimum(start[:, :1] + offsets, hi), lo), keep


def refine(forward: Forward, d_obs: torch.Tensor, w: torch.Tensor, xy0: torch.Tensor, *,
           site_m: tuple[float, float, float, float], iters: int = 8,
           local_grid: tuple[int, float, int] | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Physics refinement of a learned estimate: ``iters`` Levenberg-Marquardt steps on eq 15
    (eq 17 weights ``w``) from the network's estimate, batched. ``xy0``: one start ``(B, 2)``
    or a few ``(B, k, 2)`` (e.g. the softmax-mean position and the most probable cell's centre;
    the one with the lowest final misfit wins); ``forward`` maps ``(B, k, 2)`` ->
    ``(B, k, R, 3)``. Assumes the nuisances bound into ``forward`` (moment, heading, earth model)
    are known. ``local_grid = (n, half_width_m, keep)``: also start from the ``keep`` best points
    (by log-amplitude misfit) of an ``n x n`` grid of half-width ``half_width_m`` around the first
    start, for the few samples whose network estimate lies outside eq 15's basin (steep fields
    near the sensors). Returns the refined ``(B, 2)`` m and its misfit ``(B,)``."""
    x0, x1, y0, y1 = site_m
    lo = torch.tensor([x0, y0], dtype=torch.float64)
    hi = torch.tensor([x1, y1], dtype=torch.float64)
    start = xy0.to(torch.float64)
    start = start if start.ndim == 3 else start[:, None]
    if local_grid is not None:  # the best points of a local log-amplitude scan join the starts
        cand, keep = _scan_points(start, local_grid, lo, hi)
        with torch.no_grad():
            score = (log_amp(d_obs)[:, None] - log_amp(data_vector(forward(cand)))).square()
            best = score.sum(-1).topk(keep, dim=-1, largest=False).indices
        start = torch.cat([start, cand.gather(1, best[..., None].expand(-1, -1, 2))], 1)
    start = torch.maximum(torch.minimum(start, hi), lo)
    xy, cur = levenberg_marquardt(forward, d_obs, w, start, iters=iters, lo=lo, hi=hi)
    pick = cur.argmin(dim=-1)
    ar = torch.arange(xy.shape[0])
    return xy[ar, pick], cur[ar, pick]


def expected_misfit(n_data: int) -> float:
    """Mean eq 15 misfit at the true position under eq 16 noise with eq 17 weights: each real
    datum contributes (eta |d| r)^2 / (eta |d|)^2 = r^2 with r ~ U[-1, 1], i.e. 1/3."""
    return n_data / 3.0


def refine_gated(forward: Forward, d_obs: torch.Tensor, w: torch.Tensor, xy0: torch.Tensor,
                 fallback_starts: torch.Tensor | None = None, *,
                 site_m: tuple[float, float, float, float], iters: int = 8, gate: float = 3.0,
                 local_grid: tuple[int, float, int] | None = None,
                 retry_iters: int | None = None):
    """:func:`refine` in two passes: every sample from its first start alone (``xy0`` ``(B, 2)``),
    then only the samples whose misfit stays above ``gate`` times :func:`expected_misfit` (a fit
    that eq 16 noise does not explain: a start outside the basin) again from all their starts
    (``xy0`` plus ``fallback_starts`` ``(B, k, 2)`` and the ``local_grid`` scan). The second pass
    costs only what the few failures need; they get ``retry_iters`` steps (default ``iters``) and
    their first-pass result as one more start. Returns ``(xy (B, 2), misfit (B,), n_fallback)``."""
    xy, phi = refine(forward, d_obs, w, xy0, site_m=site_m, iters=iters)
    bad = phi > gate * expected_misfit(d_obs.shape[-1])
    n_bad = int(bad.sum())
    if n_bad:
        idx = bad.nonzero().squeeze(-1)
        starts = xy0[idx, None].to(xy.dtype)
        if fallback_starts is not None:
            starts = torch.cat([starts, fallback_starts[idx].to(xy.dtype)], 1)
        starts = torch.cat([starts, xy[idx, None]], 1)
        sub = _subset_forward(forward, idx)
        xy2, phi2 = refine(sub, d_obs[idx], w[idx], starts, site_m=site_m,
                           iters=iters if retry_iters is None else retry_iters,
                           local_grid=local_grid)
        better = phi2 < phi[idx]
        xy = xy.index_copy(0, idx, torch.where(better[:, None], xy2, xy[idx]))
        phi = phi.index_copy(0, idx, torch.where(better, phi2, phi[idx]))
    return xy, phi, n_bad


class BoundForward:
    """A field table with each sample's moment and heading bound (``(B, 1)`` each):
    ``(B, k, 2)`` m -> ``(B, k, R, 3)``; :meth:`subset` keeps the rows ``idx``."""

    def __init__(self, table, moment: torch.Tensor, heading: torch.Tensor) -> None:
        self.table, self.moment, self.heading = table, moment, heading

    def __call__(self, xy: torch.Tensor) -> torch.Tensor:
        return self.table(xy, moment=self.moment, heading=self.heading)

    def field_and_jacobian(self, xy: torch.Tensor):
        return self.table.field_and_jacobian(xy, moment=self.moment, heading=self.heading)

    def subset(self, idx: torch.Tensor) -> BoundForward:
        return BoundForward(self.table, self.moment[idx], self.heading[idx])


def _subset_forward(forward: Forward, idx: torch.Tensor) -> Forward:
    """``forward`` restricted to the samples ``idx`` (per-sample nuisances, if any, are
    subset by the forward's ``subset(idx)`` method; plain forwards take any batch)."""
    subset = getattr(forward, "subset", None)
    return subset(idx) if subset is not None else forward


def timed(fn: Callable[[], object]) -> tuple[object, float]:
    """``(fn(), wall seconds)``."""
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0
