r"""Closed-form field of a horizontal electric dipole in a conducting whole space.

Quasi-static (displacement currents dropped), :math:`e^{+i\omega t}`,
:math:`k^2 = -i\omega\mu_0\sigma` with :math:`\mathrm{Im}\,k < 0` (Ward & Hohmann 1988, eq 2.40):

.. math::  \mathbf E = \frac{e^{-ikR}}{4\pi\sigma R^3}\Big[(\hat p\cdot\hat R)\hat R\,
           (3 + 3ikR - k^2R^2) + \hat p\,(k^2R^2 - ikR - 1)\Big].

At DC this is the static dipole :math:`(3(\hat p\cdot\hat R)\hat R-\hat p)/(4\pi\sigma R^3)`.
"""

from __future__ import annotations

import math

import torch

from uwmarl.physics.layered import MU0


def hed_wholespace(
    d: torch.Tensor, p_hat: torch.Tensor, *, sigma: float, freq: float
) -> torch.Tensor:
    """Field of a unit (1 A m) dipole.

    Args:
        d: (..., 3) float64 receiver minus source, m (R > 0).
        p_hat: (..., 3) float64 unit dipole direction (broadcastable to ``d``).
        sigma: conductivity in S/m; freq: Hz.

    Returns:
        (..., 3) complex128 (Ex, Ey, Ez) in V/m.
    """
    k = torch.sqrt(torch.tensor(-1j * 2 * math.pi * freq * MU0 * sigma, dtype=torch.complex128))
    if k.imag > 0:
        k = -k
    R = torch.linalg.vector_norm(d, dim=-1, keepdim=True)
    ikr = 1j * k * R
    pr = (p_hat * d).sum(-1, keepdim=True) / R
    pref = torch.exp(-ikr) / (4 * math.pi * sigma * R**3)
    return pref * ((pr * d / R) * (3 + 3 * ikr + ikr**2) + p_hat * (-(ikr**2) - ikr - 1))


def wholespace_transforms(
    r: torch.Tensor, dz: float, *, sigma: float, freq: float
) -> torch.Tensor:
    r"""The direct wave written in the offset functions of :mod:`uwmarl.physics.layered`.

    With :math:`(\hat p\cdot d)\,d_h = \tfrac12(r^2 I + M)\hat p`, the closed form above becomes
    :math:`S = -2\pi\,c\,(A r^2/2R^2 + B)`, :math:`\tilde T = -2\pi\,c\,A/2R^2`,
    :math:`\tilde C = 2\pi\sigma\,c\,d_z A/R^2` with :math:`c = e^{-ikR}/4\pi\sigma R^3`,
    :math:`A = 3 + 3ikR - k^2R^2`, :math:`B = k^2R^2 - ikR - 1`, so it can be tabulated in ``r``
    together with the reflected part. All three are finite at ``r = 0`` (``R = |dz| > 0``).

    Args:
        r: (...) float64 horizontal offsets in m; dz: receiver depth minus source depth in m.

    Returns:
        (..., 3) complex128 [S, C~, T~].
    """
    k = torch.sqrt(torch.tensor(-1j * 2 * math.pi * freq * MU0 * sigma, dtype=torch.complex128))
    if k.imag > 0:
        k = -k
    R2 = r**2 + dz**2
    R = torch.sqrt(R2)
    ikr = 1j * k * R
    c = torch.exp(-ikr) / (4 * math.pi * sigma * R * R2)
    A = 3 + 3 * ikr + ikr**2
    B = -(ikr**2) - ikr - 1
    S = -2 * math.pi * c * (A * r**2 / (2 * R2) + B)
    T = -2 * math.pi * c * A / (2 * R2)
    C = 2 * math.pi * sigma * c * dz * A / R2
    return torch.stack([S, C, T], -1)
