r"""Spectral (wavenumber-domain) kernels of a horizontal electric dipole in a layered sea.

Conventions (empymod's): z positive down, time dependence :math:`e^{+i\omega t}`, displacement
currents neglected (:math:`\sigma/\omega\varepsilon \sim 10^8` at shaft-rate frequencies) but
induction kept. Layer 0 is the air, layer 1 the seawater, layers 2.. the seabed; ``depth[k]`` is the
interface between layers ``k`` and ``k+1``. Source and receivers are in the water (layer 1).

In each layer the transverse fields of the TM (E-type) and TE (H-type) modes obey
transmission-line equations with propagation constant :math:`\Gamma_n = \sqrt{\lambda^2 +
i\omega\mu_0\sigma_n}` and impedances :math:`Z^{TM}_n = \Gamma_n/\sigma_n`,
:math:`Z^{TE}_n = i\omega\mu_0/\Gamma_n` (Michalski & Mosig 1997). A horizontal current element is a
unit shunt current source on both lines. In the source layer, with generalized reflection
coefficients :math:`R_t, R_b` at its top and bottom (Chew 1990, eq 2.1.14), the voltage and current
are the direct wave :math:`\frac{Z}{2}e^{-\Gamma|z-z'|}` plus

.. math::  V_r = \tfrac{Z}{2}\,[P e^{-\Gamma(z-z_t)} + Q e^{-\Gamma(z_b-z)}],\qquad
           I_r = \tfrac12\,[P e^{-\Gamma(z-z_t)} - Q e^{-\Gamma(z_b-z)}],

.. math::  P = R_t\,\frac{e^{-\Gamma(z'-z_t)} + R_b e^{-\Gamma(2z_b-z'-z_t)}}
               {1-R_tR_b e^{-2\Gamma d}},\quad
           Q = R_b\,\frac{e^{-\Gamma(z_b-z')} + R_t e^{-\Gamma(z_b+z'-2z_t)}}
               {1-R_tR_b e^{-2\Gamma d}}.

Only these reflected parts are transformed numerically (the direct wave is the closed-form whole
space, :mod:`uwmarl.physics.wholespace`). With :math:`d = (x_r-x_s, y_r-y_s)` and unit dipole
direction :math:`\hat p`, the space-domain fields (eq 14 of the paper, made explicit) are

.. math::  \mathbf E_h = -\frac{1}{2\pi}\,[S\,\hat p + \tilde T\, M \hat p],\quad
           M = \begin{pmatrix} d_x^2-d_y^2 & 2d_xd_y\\ 2d_xd_y & d_y^2-d_x^2\end{pmatrix},\quad
           E_z = \frac{(\hat p\cdot d)\,\tilde C}{2\pi\sigma_1},

.. math::  S = \int \tfrac{\lambda}{2}(V^{TM}+V^{TE}) J_0(\lambda r)\,d\lambda,\quad
           \tilde T = -\int \tfrac{\lambda^3}{2}(V^{TM}-V^{TE})
           \frac{J_2(\lambda r)}{(\lambda r)^2}\,d\lambda,\quad
           \tilde C = \int \lambda^3 I^{TM}\,\frac{J_1(\lambda r)}{\lambda r}\,d\lambda,

which follow from the angular integrals of :math:`\hat k\hat k` and
:math:`(\hat z\times\hat k)(\hat z\times\hat k)` (Ward & Hohmann 1988). No angle and no division
by ``r`` appears, so the limit ``r -> 0`` is exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

MU0 = 4e-7 * math.pi  # vacuum permeability, H/m (non-magnetic sea and seabed)


@dataclass(frozen=True)
class LayerModel:
    """A validated layer stack. ``depth`` (L-1,) interface depths in m, strictly increasing;
    ``conductivity`` (L,) in S/m incl. air; ``freq`` in Hz."""

    depth: tuple[float, ...]
    conductivity: tuple[float, ...]
    freq: float

    @property
    def n_layers(self) -> int:
        return len(self.conductivity)

    @property
    def water_top(self) -> float:
        return self.depth[0]

    @property
    def water_bottom(self) -> float:
        """Seafloor depth in m (``inf`` for a two-layer air / sea model)."""
        return self.depth[1] if len(self.depth) > 1 else math.inf

    @property
    def sigma_water(self) -> float:
        return self.conductivity[1]


def reflected_path_min(model: LayerModel, z_src: float, z_rec: float) -> float:
    """Shortest reflected path ``a`` in m: the kernels decay at least like ``exp(-lambda a)``."""
    a_top = z_rec + z_src - 2 * model.water_top
    a_bot = 2 * model.water_bottom - z_rec - z_src
    return min(a_top, a_bot)


def _gamma(lam: torch.Tensor, sigma: float, zeta: complex) -> torch.Tensor:
    return torch.sqrt(lam.to(torch.complex128) ** 2 + zeta * sigma)


def _generalized_reflection(
    gam: list[torch.Tensor], sig: tuple[float, ...], thick: list[float], order: list[int], mode: str
) -> torch.Tensor:
    """Generalized reflection coefficient seen from layer ``order[0]`` looking through the layers
    ``order[1:]`` (the last one a half-space). ``thick[n]`` is the thickness of layer ``n``."""

    def r_int(n: int, m: int) -> torch.Tensor:  # interface reflection from n looking into m
        if mode == "TE":  # Z ~ 1/Gamma
            return (gam[n] - gam[m]) / (gam[n] + gam[m])
        return (sig[n] * gam[m] - sig[m] * gam[n]) / (sig[n] * gam[m] + sig[m] * gam[n])

    R = r_int(order[-2], order[-1])
    for k in range(len(order) - 3, -1, -1):
        n, m = order[k], order[k + 1]
        e = torch.exp(-2 * gam[m] * thick[m])
        rnm = r_int(n, m)
        R = (rnm + R * e) / (1 + rnm * R * e)
    return R


def reflected_kernels(
    lam: torch.Tensor, *, z_src: float, z_rec: float, model: LayerModel
) -> torch.Tensor:
    """Kernels of S, C~, T~ (reflected part only) at wavenumbers ``lam``.

    Args:
        lam: (M,) float64 horizontal wavenumbers in 1/m (may carry gradient).
        z_src, z_rec: source and receiver depths in m, inside the water layer.

    Returns:
        (M, 3) complex128: columns integrate against g_00, g_11, g_22 (see :mod:`hankel`).
    """
    zeta = 1j * 2 * math.pi * model.freq * MU0
    sig = model.conductivity
    L = model.n_layers
    gam = [_gamma(lam, s, zeta) for s in sig]
    thick = [math.inf] + [model.depth[n] - model.depth[n - 1] for n in range(1, L - 1)] + [math.inf]
    zt, zb = model.water_top, model.water_bottom
    g1 = gam[1]
    out = {}
    for mode in ("TM", "TE"):
        Rt = _generalized_reflection(gam, sig, thick, [1, 0], mode)
        if L > 2:
            Rb = _generalized_reflection(gam, sig, thick, list(range(1, L)), mode)
            d = zb - zt
            den = 1 - Rt * Rb * torch.exp(-2 * g1 * d)
            # P e^{-G(z - zt)} and Q e^{-G(zb - z)}, exponents combined (all arguments >= 0)
            p_term = Rt * (
                torch.exp(-g1 * (z_rec + z_src - 2 * zt))
                + Rb * torch.exp(-g1 * (2 * zb - z_src - zt + z_rec - zt))
            ) / den
            q_term = Rb * (
                torch.exp(-g1 * (2 * zb - z_src - z_rec))
                + Rt * torch.exp(-g1 * (2 * zb + z_src - 2 * zt - z_rec))
            ) / den
        else:  # water half-space below the surface
            p_term = Rt * torch.exp(-g1 * (z_rec + z_src - 2 * zt))
            q_term = torch.zeros_like(p_term)
        z_char = g1 / sig[1] if mode == "TM" else zeta / g1
        out[mode] = (0.5 * z_char * (p_term + q_term), 0.5 * (p_term - q_term))
    v_tm, i_tm = out["TM"]
    v_te, _ = out["TE"]
    lam_c = lam.to(torch.complex128)
    k_s = 0.5 * lam_c * (v_tm + v_te)
    k_c = lam_c**3 * i_tm
    k_t = -0.5 * lam_c**3 * (v_tm - v_te)
    return torch.stack([k_s, k_c, k_t], -1)
