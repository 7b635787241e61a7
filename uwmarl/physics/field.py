"""Public API of the forward model: the shaft-rate field of a horizontal electric dipole (eq 14).

* :func:`hed_field` — any sources against a receiver array, ``method="exact"`` (quadrature per
  offset, the reference) or ``method="fast"``.
* :class:`FieldTable` — the fast path for the workload that matters: many sources at one depth
  against a fixed receiver array. The offset-dependence is tabulated once by lagged convolution
  (:class:`~uwmarl.physics.hankel.LatticeFilter`) and interpolated with a cubic spline in ln r;
  evaluation is a few tensor operations per source-receiver pair and is differentiable in the
  source position.

Both return the direct wave in closed form plus the reflected part, in empymod's conventions
(z down, e^{+i omega t}, Ez positive down), V/m, complex128.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch
from scipy.interpolate import CubicSpline

from uwmarl.physics.hankel import LatticeFilter, quad_transform
from uwmarl.physics.layered import LayerModel, reflected_kernels, reflected_path_min
from uwmarl.physics.wholespace import wholespace_transforms

#: Offsets below R_EPS (m) are evaluated at sqrt(r^2 + R_EPS^2): the fields are even, smooth
#: functions of r, so this changes them by O((R_EPS / a)^2) < 1e-8 and keeps gradients finite.
R_EPS = 1e-3
#: Per-integrand scaling exponents for the spline (S ~ r^-3, C~ ~ r^-3, T~ ~ r^-5 at large r).
_SPLINE_POW = (3.0, 3.0, 5.0)


# --------------------------------------------------------------------------- validation


def _finite_positive(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    return v


def layer_model(freq: float, depth: Sequence[float], conductivity: Sequence[float]) -> LayerModel:
    """Validate and build a :class:`LayerModel` (ValueError naming the argument)."""
    f = _finite_positive("freq", freq)
    try:
        dep = tuple(float(x) for x in depth)
        con = tuple(float(x) for x in conductivity)
    except (TypeError, ValueError):
        raise ValueError("depth and conductivity must be sequences of numbers") from None
    if len(dep) < 1:
        raise ValueError("depth must list at least the sea surface, e.g. (0.0, 50.0)")
    if not all(math.isfinite(x) for x in dep):
        raise ValueError(f"depth must be finite, got {dep}")
    if any(b <= a for a, b in zip(dep, dep[1:])):
        raise ValueError(f"depth must be strictly increasing, got {dep}")
    if len(con) != len(dep) + 1:
        raise ValueError(
            f"conductivity needs one value per layer incl. air ({len(dep) + 1}), got {len(con)}"
        )
    for i, c in enumerate(con):
        _finite_positive(f"conductivity[{i}]", c)
    return LayerModel(depth=dep, conductivity=con, freq=f)


def _as_positions(name: str, x, *, ndim: int | None = None) -> torch.Tensor:
    t = torch.as_tensor(x, dtype=torch.float64) if not torch.is_tensor(x) else x
    if t.dtype != torch.float64:
        t = t.to(torch.float64)
    if t.ndim < 1 or t.shape[-1] != 3 or (ndim is not None and t.ndim != ndim):
        want = "(R, 3)" if ndim == 2 else "(..., 3)"
        raise ValueError(f"{name} must have shape {want}, got {tuple(t.shape)}")
    if not bool(torch.isfinite(t).all()):
        raise ValueError(f"{name} contains NaN or inf")
    return t


def _check_in_water(name: str, z: torch.Tensor, model: LayerModel) -> None:
    zmin, zmax = float(z.detach().min()), float(z.detach().max())
    top, bot = model.water_top, model.water_bottom
    if zmin < top or zmax > bot:
        bad = zmin if zmin < top else zmax
        raise ValueError(
            f"{name}: z = {bad:g} m is outside the water column [{top:g}, {bot:g}] m "
            "(sources and receivers must be in the water layer)"
        )


def _dipole_direction(heading, batch_shape: torch.Size) -> torch.Tensor:
    h = torch.as_tensor(heading, dtype=torch.float64)
    if not bool(torch.isfinite(h).all()):
        raise ValueError("heading contains NaN or inf")
    try:
        h = torch.broadcast_to(h, batch_shape)
    except RuntimeError:
        raise ValueError(
            f"heading of shape {tuple(h.shape)} does not broadcast to the sources "
            f"{tuple(batch_shape)}"
        ) from None
    return torch.stack([torch.cos(h), torch.sin(h), torch.zeros_like(h)], -1)


def _moment(moment, batch_shape: torch.Size) -> torch.Tensor:
    m = torch.as_tensor(moment, dtype=torch.float64)
    if not bool(torch.isfinite(m).all()):
        raise ValueError("moment contains NaN or inf")
    try:
        return torch.broadcast_to(m, batch_shape)
    except RuntimeError:
        raise ValueError(
            f"moment of shape {tuple(m.shape)} does not broadcast to the sources "
            f"{tuple(batch_shape)}"
        ) from None


def _cpu(x):
    return x.cpu() if torch.is_tensor(x) else x


def _a_min(model: LayerModel, z_src: float, z_rec: float) -> float:
    a = reflected_path_min(model, z_src, z_rec)
    if a < 1e-3:
        raise ValueError(
            f"src/rec: source depth {z_src:g} m and receiver depth {z_rec:g} m are both on the "
            "same interface; move one at least 1 mm into the water"
        )
    return a


# --------------------------------------------------------------------------- assembly


def _assemble(
    ints: torch.Tensor, d: torch.Tensor, p_hat: torch.Tensor, sigma_w: float
) -> torch.Tensor:
    """Fields from the three offset functions (see :mod:`uwmarl.physics.layered`).

    ints (..., 3) complex [S, C~, T~]; d (..., 3) rec - src; p_hat (..., 3). Returns (..., 3).
    """
    re = _assemble_real(ints.real, d, p_hat, sigma_w)
    im = _assemble_real(ints.imag, d, p_hat, sigma_w)
    return torch.complex(re, im)


def _assemble_real(
    ints: torch.Tensor, d: torch.Tensor, p_hat: torch.Tensor, sigma_w: float
) -> torch.Tensor:
    """:func:`_assemble` for the real (or imaginary) parts alone: the geometry is real."""
    S, C, T = ints.unbind(-1)
    dx, dy = d[..., 0], d[..., 1]
    px, py = p_hat[..., 0], p_hat[..., 1]
    mxx = dx * dx - dy * dy
    mxy = 2 * dx * dy
    ex = -(S * px + T * (mxx * px + mxy * py)) / (2 * math.pi)
    ey = -(S * py + T * (mxy * px - mxx * py)) / (2 * math.pi)
    ez = (px * dx + py * dy) * C / (2 * math.pi * sigma_w)
    return torch.stack([ex, ey, ez], -1)


def _offsets(d: torch.Tensor) -> torch.Tensor:
    return torch.sqrt(d[..., 0] ** 2 + d[..., 1] ** 2 + R_EPS**2)


def _prepare(src, rec, freq, depth, conductivity, moment, heading):
    model = layer_model(freq, depth, conductivity)
    src = _as_positions("src", src)
    rec = _as_positions("rec", rec, ndim=2)
    if rec.shape[0] == 0:
        raise ValueError("rec must hold at least one receiver")
    _check_in_water("src", src[..., 2], model)
    _check_in_water("rec", rec[:, 2], model)
    batch = src.shape[:-1]
    p_hat = _dipole_direction(heading, batch)[..., None, :]  # (..., 1, 3)
    mom = _moment(moment, batch)[..., None, None]
    d = rec - src[..., None, :]  # (..., R, 3)
    if bool((torch.linalg.vector_norm(d.detach(), dim=-1) < 1e-9).any()):
        raise ValueError("src: a source coincides with a receiver (the field is singular there)")
    return model, src, rec, d, p_hat, mom


def hed_field(
    src,
    rec,
    *,
    freq: float,
    depth: Sequence[float],
    conductivity: Sequence[float],
    moment=1.0,
    heading=0.0,
    method: str = "exact",
) -> torch.Tensor:
    """Electric field of a horizontal electric dipole in a layered sea (eq 14).

    Args:
        src: (..., 3) source positions [x, y, z] in m, z positive down, in the water layer.
        rec: (R, 3) receiver positions in m, in the water layer (a receiver on the seafloor
            belongs to the water, as in empymod).
        freq: frequency in Hz (> 0).
        depth: interface depths in m, strictly increasing, e.g. ``(0.0, 50.0)``.
        conductivity: one conductivity per layer incl. air in S/m, e.g. ``(1e-8, 3.33, 1.0)``.
        moment: dipole moment in A m (scalar or tensor broadcastable to ``src.shape[:-1]``).
        heading: dipole heading in rad, 0 = x-directed (scalar or broadcastable tensor).
        method: ``"exact"`` (Gauss-Legendre quadrature per offset) or ``"fast"``
            (:class:`FieldTable` per source depth).

    Returns:
        (..., R, 3) complex128 (Ex, Ey, Ez) in V/m, e^{+i omega t}, Ez positive down.
        Differentiable with respect to the source x, y.

    Raises:
        ValueError: one line naming the offending argument.
    """
    if method not in ("exact", "fast"):
        raise ValueError(f"method must be 'exact' or 'fast', got {method!r}")
    model, src, rec, d, p_hat, mom = _prepare(src, rec, freq, depth, conductivity, moment, heading)
    if method == "fast":
        batch = src.shape[:-1]
        xy, zs_all = src[..., :2].reshape(-1, 2), src[..., 2].detach().reshape(-1)
        mom_f = mom.reshape(*batch).reshape(-1) if mom.numel() > 1 else mom.reshape(())
        hd = torch.broadcast_to(torch.as_tensor(heading, dtype=torch.float64), batch).reshape(-1)
        mom_f = torch.broadcast_to(mom_f, zs_all.shape)
        r_max = max(float(_offsets(d.detach()).max()) * 1.01, 2.0e4)
        parts, index = [], []
        for zs in torch.unique(zs_all).tolist():
            sel = torch.nonzero(zs_all == zs).squeeze(-1)
            table = FieldTable(
                rec, source_depth=zs, freq=freq, depth=depth, conductivity=conductivity,
                r_max=r_max,
            )
            parts.append(table(xy[sel], moment=mom_f[sel], heading=hd[sel]))
            index.append(sel)
        order = torch.argsort(torch.cat(index))
        return torch.cat(parts, 0)[order].reshape(*batch, rec.shape[0], 3)

    flat_d = d.reshape(-1, rec.shape[0], 3)
    zs_flat = src[..., 2].detach().reshape(-1)
    rows = []
    for i in range(flat_d.shape[0]):
        cols = []
        for k in range(rec.shape[0]):
            zr, zs = float(rec[k, 2]), float(zs_flat[i])
            r = _offsets(flat_d[i, k : k + 1])
            refl = quad_transform(
                lambda lam, zs=zs, zr=zr: reflected_kernels(lam, z_src=zs, z_rec=zr, model=model),
                r,
                a_min=_a_min(model, zs, zr),
            )
            direct = wholespace_transforms(r, zr - zs, sigma=model.sigma_water, freq=model.freq)
            cols.append((refl + direct)[0])
        rows.append(torch.stack(cols, 0))
    ints = torch.stack(rows, 0).reshape(*d.shape[:-1], 3)
    return mom * _assemble(ints, d, p_hat, model.sigma_water)


class FieldTable:
    """Fast path: fields of sources at one depth against a fixed receiver array.

    Built once per receiver depth: the three offset functions (reflected part by lagged
    convolution on a log-offset lattice, plus the closed-form direct wave) are tabulated and fitted
    by a cubic spline in ln r, scaled by ``(r^2 + a^2)^(p/2)`` to flatten their range. Each call
    evaluates the spline and the angular assembly for every source-receiver pair.

    Args:
        rec: (R, 3) receiver positions in m (in the water layer).
        source_depth: depth of every source in m.
        freq, depth, conductivity: as in :func:`hed_field`.
        r_max: largest horizontal offset in m the table must serve (default 20 km).
        delta: kernel lattice spacing in ln(lambda); offsets are tabulated ``oversample`` times
            finer (default 0.05 / 4: a 12 m step at 1 km, 50 m at 4 km).
    """

    def __init__(
        self,
        rec,
        *,
        source_depth: float,
        freq: float,
        depth: Sequence[float],
        conductivity: Sequence[float],
        r_max: float = 2.0e4,
        delta: float = 0.05,
        oversample: int = 4,
    ):
        self.model = layer_model(freq, depth, conductivity)
        self.rec = _as_positions("rec", rec, ndim=2).detach().clone()
        if self.rec.shape[0] == 0:
            raise ValueError("rec must hold at least one receiver")
        self.source_depth = float(source_depth)
        if not math.isfinite(self.source_depth):
            raise ValueError(f"source_depth must be finite, got {source_depth!r}")
        _check_in_water("source_depth", torch.tensor([self.source_depth]), self.model)
        _check_in_water("rec", self.rec[:, 2], self.model)
        self.r_max = _finite_positive("r_max", r_max)
        z_unique, self._rec_group = torch.unique(self.rec[:, 2], return_inverse=True)
        coef, u0, scale_a = [], [], []
        for zr in z_unique.tolist():
            a = _a_min(self.model, self.source_depth, zr)
            filt = LatticeFilter(
                r_min=R_EPS, r_max=self.r_max, a_min=a, delta=delta, oversample=oversample
            )
            lam = torch.as_tensor(filt.lam, dtype=torch.float64)
            kern = reflected_kernels(lam, z_src=self.source_depth, z_rec=zr, model=self.model)
            r_lat = torch.as_tensor(filt.r, dtype=torch.float64)
            direct = wholespace_transforms(
                r_lat, zr - self.source_depth, sigma=self.model.sigma_water, freq=self.model.freq
            )
            vals = (filt.transform(kern) + direct).numpy()  # (N, 3) on filt.r
            u = np.log(filt.r)
            w = ((filt.r**2 + a**2) / a**2)[:, None] ** (np.array(_SPLINE_POW)[None, :] / 2)
            spl = CubicSpline(u, vals * w, axis=0)
            c = spl.c[::-1].transpose(1, 0, 2)  # (N-1, 4, 3), lowest order first
            coef.append(torch.as_tensor(np.concatenate([c.real, c.imag], -1)))  # (N-1, 4, 6)
            self._n_seg = c.shape[0]
            u0.append(u[0])
            scale_a.append(a)
        # coef: (G * (N-1), 24) real; row = segment, columns = 4 powers of t = u - u_k, each
        # [Re S, Re C~, Re T~, Im S, Im C~, Im T~]; receivers index it through their depth group.
        self._coef = torch.stack(coef, 0).reshape(-1, 24).contiguous()
        g = self._rec_group
        self._seg0 = (g * self._n_seg)[None, :]  # (1, R) first segment of each receiver
        self._u0 = torch.tensor(u0, dtype=torch.float64)[g][None, :]
        self._a2 = (torch.tensor(scale_a, dtype=torch.float64) ** 2)[g][None, :]
        self._rec_xy = (self.rec[:, 0][None, :], self.rec[:, 1][None, :])
        coplanar = self.rec[:, 2] == self.source_depth
        self._coplanar = coplanar if bool(coplanar.any()) else None
        self._du = float(np.diff(u[:2])[0])

    #: Source-receiver pairs per evaluation chunk: keeps every intermediate in cache.
    CHUNK_PAIRS = 1 << 15

    def _eval(self, x: torch.Tensor, y: torch.Tensor, px, py, mom, jac: bool = False):
        """Fields for P sources: x, y (P, 1); px, py, mom (P, 1) -> (P, R, 3) complex; with
        ``jac`` also their derivatives with respect to the source's x and y, (P, R, 3, 2)
        complex, in closed form (the chain rule through the spline, the scaling and the angular
        assembly: one pass instead of one dual pass per coordinate)."""
        rx, ry = self._rec_xy
        dx, dy = rx - x, ry - y  # (P, R)
        r2 = dx * dx + dy * dy + R_EPS**2
        r_big = float(r2.detach().max())
        if r_big > self.r_max**2:
            raise ValueError(
                f"src_xy: horizontal offset {r_big**0.5:.4g} m exceeds the table's r_max = "
                f"{self.r_max:.4g} m (build the FieldTable with a larger r_max)"
            )
        if self._coplanar is not None and bool(
            (r2.detach()[:, self._coplanar] < R_EPS**2 + 1e-18).any()
        ):
            raise ValueError("src_xy: a source coincides with a receiver (the field is singular)")
        u = 0.5 * torch.log(r2)
        k = ((u.detach() - self._u0) / self._du).floor_().clamp_(0, self._n_seg - 1).long()
        t = (u - (self._u0 + k * self._du)).reshape(-1, 1)
        c = self._coef.index_select(0, (self._seg0 + k).reshape(-1)).view(-1, 4, 6)
        val = torch.addcmul(c[:, 2], c[:, 3], t)
        val = torch.addcmul(c[:, 1], val, t)
        val = torch.addcmul(c[:, 0], val, t).view(*dx.shape, 6)
        # undo the (r^2 + a^2)^(p/2) scaling (p = 3 for S and C~, 5 for T~, see _SPLINE_POW)
        q = (r2 + self._a2) / self._a2
        w3 = q * torch.sqrt(q)
        S_re, C_re, T_re, S_im, C_im, T_im = val.unbind(-1)
        inv3, inv5 = mom / w3, mom / (w3 * q)
        mxx = dx * dx - dy * dy
        mxy = 2 * dx * dy
        ax = mxx * px + mxy * py  # (M p)_x
        ay = mxy * px - mxx * py  # (M p)_y
        two_pi_sigma = 2 * math.pi * self.model.sigma_water
        pd = (px * dx + py * dy) / two_pi_sigma
        c0 = -1.0 / (2 * math.pi)
        out = torch.stack(
            [
                c0 * (S_re * px * inv3 + T_re * ax * inv5),
                c0 * (S_re * py * inv3 + T_re * ay * inv5),
                pd * C_re * inv3,
                c0 * (S_im * px * inv3 + T_im * ax * inv5),
                c0 * (S_im * py * inv3 + T_im * ay * inv5),
                pd * C_im * inv3,
            ],
            -1,
        )
        field = torch.complex(out[..., :3], out[..., 3:])
        if not jac:
            return field
        # derivatives with respect to the source's (x, y): a trailing axis of 2; d(dx) = (-1, 0),
        # d(dy) = (0, -1)
        g = lambda a, b: torch.stack([a, b], -1)  # noqa: E731
        d_r2 = g(-2 * dx, -2 * dy)  # (P, R, 2)
        d_t = (d_r2 / (2 * r2)[..., None]).reshape(-1, 1, 2)
        slope = torch.addcmul(2 * c[:, 2], 3 * c[:, 3], t)
        slope = torch.addcmul(c[:, 1], slope, t)  # d val / d t, (P R, 6)
        d_val = (slope[..., None] * d_t).view(*dx.shape, 6, 2)
        dS_re, dC_re, dT_re, dS_im, dC_im, dT_im = d_val.unbind(-2)
        d_q = d_r2 / self._a2[..., None]
        d_inv3 = (-1.5 * inv3 / q)[..., None] * d_q
        d_inv5 = (-2.5 * inv5 / q)[..., None] * d_q
        d_mxx = g(-2 * dx, 2 * dy)
        d_mxy = g(-2 * dy, -2 * dx)
        pxe, pye = px[..., None], py[..., None]
        d_ax = d_mxx * pxe + d_mxy * pye
        d_ay = d_mxy * pxe - d_mxx * pye
        d_pd = g(-px.expand_as(dx), -py.expand_as(dy)) / two_pi_sigma
        e = lambda v: v[..., None]  # noqa: E731

        def horizontal(S, dS, T, dT, p, a, d_a):
            return c0 * (dS * p[..., None] * e(inv3) + e(S * p) * d_inv3
                         + dT * e(a * inv5) + e(T) * d_a * e(inv5) + e(T * a) * d_inv5)

        def vertical(C, dC):
            return d_pd * e(C * inv3) + e(pd) * dC * e(inv3) + e(pd * C) * d_inv3

        d_out = torch.stack(
            [
                horizontal(S_re, dS_re, T_re, dT_re, px, ax, d_ax),
                horizontal(S_re, dS_re, T_re, dT_re, py, ay, d_ay),
                vertical(C_re, dC_re),
                horizontal(S_im, dS_im, T_im, dT_im, px, ax, d_ax),
                horizontal(S_im, dS_im, T_im, dT_im, py, ay, d_ay),
                vertical(C_im, dC_im),
            ],
            -2,
        )  # (P, R, 6, 2)
        return field, torch.complex(d_out[..., :3, :], d_out[..., 3:, :])

    def __call__(self, src_xy, *, moment=1.0, heading=0.0) -> torch.Tensor:
        """Fields of sources at ``(x, y, source_depth)``.

        Args:
            src_xy: (..., 2) float64 source x, y in m (may require grad).
            moment, heading: scalars or tensors broadcastable to ``src_xy.shape[:-1]``.

        Returns:
            (..., R, 3) complex128 (Ex, Ey, Ez) in V/m.
        """
        return self._run(src_xy, moment, heading, jac=False)

    def field_and_jacobian(self, src_xy, *, moment=1.0, heading=0.0):
        """``(field (..., R, 3), d field / d (x, y) (..., R, 3, 2))`` complex128, the derivative
        in closed form (equal to automatic differentiation of :meth:`__call__` to rounding)."""
        return self._run(src_xy, moment, heading, jac=True)

    def _run(self, src_xy, moment, heading, *, jac: bool):
        xy = torch.as_tensor(src_xy, dtype=torch.float64) if not torch.is_tensor(src_xy) else src_xy
        if xy.ndim < 1 or xy.shape[-1] != 2:
            raise ValueError(f"src_xy must have shape (..., 2), got {tuple(xy.shape)}")
        if xy.dtype != torch.float64:
            xy = xy.to(torch.float64)
        if not bool(torch.isfinite(xy).all()):
            raise ValueError("src_xy contains NaN or inf")
        # the table lives on the CPU (float64 splines); results go back to the caller's device
        device = xy.device
        xy = xy.cpu()
        batch = xy.shape[:-1]
        p_hat = _dipole_direction(_cpu(heading), batch).reshape(-1, 3)
        mom = _moment(_cpu(moment), batch).reshape(-1, 1)
        flat = xy.reshape(-1, 2)
        n_rec = self.rec.shape[0]
        step = max(1, self.CHUNK_PAIRS // n_rec)
        parts = [
            self._eval(
                flat[i : i + step, :1], flat[i : i + step, 1:], p_hat[i : i + step, :1],
                p_hat[i : i + step, 1:2], mom[i : i + step], jac=jac,
            )
            for i in range(0, flat.shape[0], step)
        ]
        if not jac:
            out = torch.cat(parts, 0) if parts else torch.empty(0, n_rec, 3,
                                                                dtype=torch.complex128)
            return out.reshape(*batch, n_rec, 3).to(device)
        if not parts:
            empty = torch.empty(0, n_rec, 3, dtype=torch.complex128)
            parts = [(empty, empty[..., None].expand(-1, -1, -1, 2))]
        out = torch.cat([f for f, _ in parts], 0).reshape(*batch, n_rec, 3).to(device)
        d_out = torch.cat([d for _, d in parts], 0).reshape(*batch, n_rec, 3, 2).to(device)
        return out, d_out
