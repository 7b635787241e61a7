r"""Measurement noise (eq 16), data weighting (eq 17) and the inversion misfit (eq 15).

The inversion data vector ``d`` holds the real and imaginary parts of the field components
(Sec II-D): :func:`data_vector` flattens a complex field ``(..., R, 3)`` into ``(..., 2 * R * 3)``
real data, real parts first.
"""

from __future__ import annotations

import torch


def add_noise(
    field: torch.Tensor,
    eta: float,
    *,
    generator: torch.Generator,
    floor: float = 0.0,
    relative_to: str = "datum",
) -> torch.Tensor:
    r"""Eq 16: :math:`G = A\,\eta\,r`, :math:`r \sim U[-1, 1]` drawn per datum.

    Real and imaginary parts get independent draws. ``A`` is the datum's own magnitude
    (``relative_to="datum"``, so each datum is off by at most ``eta`` of itself, the model behind
    eq 17) or the complex amplitude ``|E|`` of the component (``"amplitude"``). An optional
    additive floor ``floor * r'`` in V/m (independent draws, off by default) models an instrument
    noise level, against which the purely relative model is optimistic for weak data.

    Args:
        field: complex (...) field in V/m.
        eta: relative noise level (0.1 = 10 %), >= 0.
        generator: the caller's seeded ``torch.Generator`` (the global RNG is never used).
        floor: additive noise amplitude in V/m, >= 0.

    Returns:
        complex tensor like ``field``.
    """
    if not eta >= 0:
        raise ValueError(f"eta (noise level) must be >= 0, got {eta!r}")
    if not floor >= 0:
        raise ValueError(f"floor (noise floor in V/m) must be >= 0, got {floor!r}")
    if relative_to not in ("datum", "amplitude"):
        raise ValueError(f"relative_to must be 'datum' or 'amplitude', got {relative_to!r}")
    re, im = field.real, field.imag
    real_dtype = re.dtype

    def u() -> torch.Tensor:
        return 2 * torch.rand(re.shape, generator=generator, dtype=real_dtype) - 1

    if relative_to == "datum":
        a_re, a_im = re.abs(), im.abs()
    else:
        a_re = a_im = field.abs()
    re = re + a_re * eta * u()
    im = im + a_im * eta * u()
    if floor > 0:
        re = re + floor * u()
        im = im + floor * u()
    return torch.complex(re, im)


def data_vector(field: torch.Tensor) -> torch.Tensor:
    """(..., R, 3) complex -> (..., 2 * R * 3) real: real parts, then imaginary parts."""
    flat = field.flatten(-2)
    return torch.cat([flat.real, flat.imag], -1)


def data_weights(d: torch.Tensor, rel_err: float, floor) -> torch.Tensor:
    r"""Eq 17: :math:`W_d = \mathrm{diag}(1 / (|d_i| r_i + \eta_m))`, returned as its diagonal.

    ``rel_err`` is the estimated relative error of each datum (``eta`` for eq 16 noise) and
    ``floor`` (:math:`\eta_m`, V/m) the noise lower bound that stops the inversion from
    over-weighting low-amplitude data: a number, or a tensor broadcastable to ``d`` (e.g. one
    floor per sample, ``(..., 1)``, when the field spans decades between samples). ``floor > 0``
    is required (otherwise a zero datum has infinite weight).
    """
    if not rel_err >= 0:
        raise ValueError(f"rel_err must be >= 0, got {rel_err!r}")
    if torch.is_tensor(floor):
        if not bool((floor > 0).all()):
            raise ValueError("floor (eta_m) must be > 0 everywhere")
    elif not floor > 0:
        raise ValueError(f"floor (eta_m) must be > 0, got {floor!r}")
    return 1.0 / (d.abs() * rel_err + floor)


def misfit(d: torch.Tensor, pred: torch.Tensor, weights: torch.Tensor) -> torch.Tensor:
    r"""Eq 15: :math:`\phi = \|W_d (d - F(m))\|^2` over the last dimension.

    Args:
        d: (..., Nd) observed data; pred: (..., Nd) forward-modelled data F(m);
        weights: (..., Nd) diagonal of W_d (broadcastable).
    """
    return ((weights * (d - pred)) ** 2).sum(-1)
