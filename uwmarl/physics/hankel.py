r"""Hankel transforms of the layered-earth kernels.

Every field integral here has the form

.. math::  F(r) = \int_0^\infty K(\lambda)\, g_{\nu\mu}(\lambda r)\, d\lambda,
           \qquad g_{\nu\mu}(t) = J_\nu(t)\, t^{-\mu},

with :math:`(\nu, \mu) \in \{(0, 0), (1, 1), (2, 2)\}`. The three ``g`` are finite and smooth at
``t = 0``, so the fields have an exact, finite limit when the source is straight above a receiver.
``K`` depends on the layer model and the source/receiver depths but not on the offset ``r``, and
decays like :math:`e^{-\lambda a}` where ``a`` is the shortest reflected path (the direct wave is
handled in closed form, see :mod:`uwmarl.physics.wholespace`).

Two independent evaluators:

* :func:`quad_transform` — composite Gauss-Legendre quadrature, panels between the half-periods of
  the Bessel function and on a geometric grid for the kernel's own structure, truncated where the
  kernel has decayed by ``e^{-36}``. Accurate to ~1e-10, differentiable in ``r`` (nodes are fixed in
  ``t = lambda r``), and costly for large ``r``: it is the *exact* path.
* :class:`LatticeFilter` — a digital filter on a logarithmic lattice, derived analytically
  (Johansen & Sorensen 1979): with :math:`\lambda = e^{-y}`, :math:`r = e^{x}`,
  :math:`e^{x} F(e^{x}) = \int k(y)\, h(x - y)\, dy` with :math:`k(y) = K(e^{-y})` and
  :math:`h(s) = e^{s} g(e^{s})`. The kernels are band-limited in ``y`` (their spectra decay like
  :math:`e^{-\pi|\omega|/2}`), so sampling ``k`` at spacing :math:`\Delta` and band-limiting ``h``
  gives :math:`F(r) = r^{-1}\sum_j K(\lambda_j)\, \varphi(\ln r + \ln \lambda_j)` with
  :math:`\varphi(s) = \frac{\Delta}{2\pi}\int W(\omega)\,\hat h(\omega)\, e^{i\omega s} d\omega`.
  :math:`\hat h` is the Mellin transform of :math:`J_\nu`, known in closed form
  (:math:`2^{z-1}\Gamma(\frac{\nu+z}{2})/\Gamma(\frac{\nu-z}{2}+1)`, :math:`z = 1-\mu-i\omega`),
  and ``W`` is an erfc-edged window below the Nyquist frequency :math:`\pi/\Delta`. On the lattice
  :math:`r_n = e^{n\Delta}` the sum is a discrete correlation: one kernel evaluation serves every
  offset (lagged convolution). Accuracy ~1e-12 relative to :math:`\max_r |r F(r)|` on test pairs.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
import torch
from scipy.special import erfc, jv, loggamma, roots_legendre

#: The three (nu, mu) integrands used by the field assembly.
ORDERS: tuple[tuple[int, int], ...] = ((0, 0), (1, 1), (2, 2))

#: Kernels are truncated at lambda * a = KERNEL_DECAY (e^-36 ~ 2e-16).
KERNEL_DECAY = 36.0


def bessel_g(nu: int, mu: int, t: np.ndarray) -> np.ndarray:
    """``J_nu(t) * t**-mu`` with its finite limit at t = 0 (float64 numpy)."""
    t = np.asarray(t, dtype=np.float64)
    out = np.empty_like(t)
    small = t < 1e-3
    ts = t[small]
    # Series: J_nu(t) t^-nu = (1/2)^nu / nu! * (1 - t^2/(4(nu+1)) + t^4/(32(nu+1)(nu+2)))
    c = 0.5**nu / math.factorial(nu)
    out[small] = c * (1 - ts**2 / (4 * (nu + 1)) + ts**4 / (32 * (nu + 1) * (nu + 2)))
    tl = t[~small]
    out[~small] = jv(nu, tl) / tl**mu
    return out


# --------------------------------------------------------------------------- exact quadrature


@functools.lru_cache(maxsize=8)
def _gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = roots_legendre(n)
    return (x + 1) / 2, w / 2


def _panel_nodes(r: float, lam_max: float, lam_min: float, n_gl: int) -> tuple[np.ndarray, ...]:
    """Gauss-Legendre nodes/weights in ``lambda`` for one offset ``r`` (float64 numpy).

    Panels: a geometric grid (8 per decade) from ``lam_min`` resolves the kernel; above the first
    half-period of the Bessel function, panels are at most ``pi / r`` wide.
    """
    geo = np.geomspace(lam_min, lam_max, int(np.ceil(8 * np.log10(lam_max / lam_min))) + 1)
    if r > 0 and lam_max * r > np.pi:
        osc = np.arange(1, int(lam_max * r / np.pi) + 1) * (np.pi / r)
        edges = np.union1d(geo, osc)
    else:
        edges = geo
    edges = np.concatenate([[0.0], edges])
    x, w = _gauss_legendre(n_gl)
    a, b = edges[:-1, None], edges[1:, None]
    nodes = (a + (b - a) * x[None, :]).ravel()
    weights = ((b - a) * w[None, :]).ravel()
    return nodes, weights


def quad_transform(
    kernel: Callable[[torch.Tensor], torch.Tensor],
    r: torch.Tensor,
    *,
    a_min: float,
    n_gl: int = 8,
) -> torch.Tensor:
    """Exact-path Hankel transforms for each offset in ``r``.

    Args:
        kernel: maps ``lam`` (M,) float64 to ``(M, 3)`` complex128, the kernels of the three
            :data:`ORDERS` (column ``k`` is integrated against ``g_{ORDERS[k]}``).
        r: (P,) float64 offsets in m, > 0 (may require grad).
        a_min: shortest reflected path in m; the kernel is truncated at ``KERNEL_DECAY / a_min``.

    Returns:
        (P, 3) complex128, differentiable with respect to ``r``.
    """
    lam_max = KERNEL_DECAY / a_min
    lam_min = lam_max * 1e-12
    out = []
    r_det = r.detach().cpu().numpy()
    for p in range(r.shape[0]):
        r0 = float(r_det[p])
        lam0, w0 = _panel_nodes(r0, lam_max, lam_min, n_gl)
        t = lam0 * r0  # fixed in t = lambda r, so lambda = t / r carries the r-dependence
        g = np.stack([bessel_g(nu, mu, t) for nu, mu in ORDERS], axis=-1)
        g = torch.as_tensor(g, dtype=torch.float64, device=r.device)
        scale = r0 / r[p]  # == 1 in value, carries d/dr
        lam = torch.as_tensor(lam0, dtype=torch.float64, device=r.device) * scale
        w = torch.as_tensor(w0, dtype=torch.float64, device=r.device) * scale
        out.append(((w[:, None] * g) * kernel(lam)).sum(0))
    return torch.stack(out, 0)


# --------------------------------------------------------------------------- lattice filter


def _mellin_bessel(omega: np.ndarray, nu: int, mu: int) -> np.ndarray:
    """``int_0^inf J_nu(t) t^-mu t^(-i omega) dt`` (closed form, complex)."""
    z = 1.0 - mu - 1j * omega
    return np.exp((z - 1) * np.log(2.0) + loggamma((nu + z) / 2) - loggamma((nu - z) / 2 + 1))


#: Lattice indices m (s = m delta) for which phi is tabulated: far beyond where it matters.
_M_RANGE = 4096


@functools.lru_cache(maxsize=16)
def _phi_table(delta: float, nu: int, mu: int, oversample: int = 1) -> np.ndarray:
    """Filter values ``phi(m * delta / oversample)`` for m in [-M, M), M = _M_RANGE * oversample.

    With midpoint nodes omega_k = (k + 1/2) d_omega on [0, pi/delta] and
    d_omega * delta / oversample = pi / n, the Fourier integral is a length-2n inverse DFT; phi is
    real since H(-omega) = conj(H(omega)).
    """
    om_nyq = np.pi / delta
    # erfc edge: W = 1 - 1e-11 up to om_nyq - 9.6 w (31 rad/unit for delta = 0.05, where the
    # kernels' spectra are down to ~e^{-pi 31 / 2}) and W = 1e-11 at the Nyquist frequency.
    width = 0.05 * om_nyq
    centre = om_nyq - 4.8 * width
    n = 2 * _M_RANGE * oversample
    d_om = om_nyq / (2 * _M_RANGE)
    om = (np.arange(n) + 0.5) * d_om
    om = om[: 2 * _M_RANGE]  # nodes up to the Nyquist frequency of the kernel lattice
    hw = _mellin_bessel(om, nu, mu) * (0.5 * erfc((om - centre) / width))
    spec = np.zeros(2 * n, dtype=np.complex128)
    spec[: hw.size] = hw
    m = np.arange(-_M_RANGE * oversample, _M_RANGE * oversample)
    # sum_k H_k exp(i (k + 1/2) d_om m delta) = exp(i pi m / 2n) * sum_k H_k exp(2 pi i k m / 2n)
    series = np.fft.ifft(spec) * (2 * n)
    vals = np.exp(1j * np.pi * m / (2 * n)) * series[m % (2 * n)]
    return (delta / np.pi) * d_om * vals.real


class LatticeFilter:
    """Lagged-convolution evaluation of the three transforms on ``r_n = exp(n * delta / q)``.

    The kernel is sampled on ``lambda_j = exp(-j * delta)``; the offsets on a lattice ``q`` times
    finer (``q = oversample``), which only needs ``phi`` at finer shifts. The finer offset lattice
    lets a cubic spline follow the seabed lateral wave (``exp(-(1+i) r / skin depth)``) out to
    kilometres.

    Args:
        r_min, r_max: offsets to cover in m.
        a_min: shortest reflected path in m (sets the kernel's upper cut-off).
        delta: kernel lattice spacing in ln(lambda) (0.05 = 46 points per decade).
        oversample: offset lattice refinement ``q``.
    """

    def __init__(
        self, *, r_min: float, r_max: float, a_min: float, delta: float = 0.05, oversample: int = 1
    ):
        self.delta = delta
        q = int(oversample)
        step = delta / q
        self.n = np.arange(math.floor(math.log(r_min) / step) - 2,
                           math.ceil(math.log(r_max) / step) + 3)
        self.r = np.exp(self.n * step)
        lam_max = KERNEL_DECAY / a_min
        # phi(s) decays like a Gaussian for s > ~4 and like e^{s} for s -> -inf: below
        # ln(r lambda) = -40 nothing contributes at 1e-16.
        j_lo = math.floor(-math.log(lam_max) / delta)  # lambda_j = exp(-j delta) <= lam_max
        j_hi = math.ceil((40.0 + math.log(self.r[-1])) / delta)
        self.j = np.arange(j_lo, j_hi + 1)
        self.lam = np.exp(-self.j * delta)
        m = self.n[:, None] - q * self.j[None, :]  # s = ln r_n + ln lam_j = m * delta / q
        half = _M_RANGE * q
        if m.min() < -half or m.max() >= half:
            raise ValueError("offset range too wide for the lattice filter")
        self._mats = [
            torch.as_tensor(_phi_table(delta, nu, mu, q)[m + half] / self.r[:, None])
            for nu, mu in ORDERS
        ]

    def transform(self, kernel_values: torch.Tensor) -> torch.Tensor:
        """(J, 3) complex kernel on ``self.lam`` -> (N, 3) complex transforms on ``self.r``."""
        cols = []
        for k, mat in enumerate(self._mats):
            kv = kernel_values[:, k]
            cols.append(torch.complex(mat @ kv.real, mat @ kv.imag))
        return torch.stack(cols, -1)
