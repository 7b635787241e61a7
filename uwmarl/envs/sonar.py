"""Sonar detection and acoustic links (Sec II-B, eqs 6-10 and 12). All levels in dB.

* ``transmission_loss_db``: eq 7, spherical spreading plus Thorp absorption (eq 8).
  Ranges in m, absorption in dB/km, frequency in kHz. Ranges below 1 m are clamped to 1 m (the
  reference distance of SL), so TL >= 0.
* ``ambient_noise_db``: eqs 9-10, turbulence, shipping, wind and thermal noise PSDs summed as
  powers (not dB) and returned as 10 log10 of the sum, in dB re 1 uPa^2/Hz.
* ``echo_margin_db`` (eq 6, two-way, detection if >= 0) and ``link_snr_db`` (eq 12, one-way).

Everything broadcasts over any tensor shape; scalars may be floats.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor


def thorp_absorption_db_per_km(f_khz: float | Tensor) -> float | Tensor:
    """Eq 8: a(f) = 0.11 f^2/(1+f^2) + 44 f^2/(4100+f^2) + 2.75e-4 f^2 + 0.003, f in kHz, dB/km."""
    f2 = f_khz * f_khz
    return 0.11 * f2 / (1 + f2) + 44 * f2 / (4100 + f2) + 2.75e-4 * f2 + 0.003


def transmission_loss_db(range_m: Tensor, f_khz: float) -> Tensor:
    """Eq 7: TL = 20 log10(d) + d a(f) 1e-3 (d in m, so d 1e-3 is km); d clamped to >= 1 m."""
    d = range_m.clamp_min(1.0)
    return torch.log10(d).mul_(20.0).add_(d, alpha=thorp_absorption_db_per_km(f_khz) * 1e-3)


def noise_components_db(f_khz: float, shipping: float, wind_mps: float) -> dict[str, float]:
    """Eq 10: 10 log10 of each noise PSD (uPa^2/Hz) at f kHz, shipping s in [0, 1], wind m/s."""
    lg = math.log10
    return {
        "turbulence": 17.0 - 30.0 * lg(f_khz),
        "shipping": 30.0 + 20.0 * shipping + 26.0 * lg(f_khz) - 60.0 * lg(f_khz + 0.03),
        "wind": 50.0 + 7.5 * math.sqrt(wind_mps) + 20.0 * lg(f_khz) - 40.0 * lg(f_khz + 0.4),
        "thermal": -15.0 + 20.0 * lg(f_khz),
    }


def ambient_noise_db(f_khz: float, shipping: float, wind_mps: float) -> float:
    """Eq 9: NL = 10 log10(N_t + N_s + N_w + N_th), the component PSDs added as powers."""
    comps = noise_components_db(f_khz, shipping, wind_mps)
    return 10.0 * math.log10(sum(10.0 ** (c / 10.0) for c in comps.values()))


def _echo_budget_db(
    source_level_db: float, target_strength_db: float, noise_db: float, directivity_db: float,
    threshold_db: float,
) -> float:
    """The range-independent part of eq 6: SL + TS - NL + DI - DT (dB)."""
    return source_level_db + target_strength_db - noise_db + directivity_db - threshold_db


def echo_margin_db(
    range_m: Tensor,
    *,
    f_khz: float,
    source_level_db: float,
    target_strength_db: float,
    noise_db: float,
    directivity_db: float,
    threshold_db: float,
) -> Tensor:
    """Eq 6: EM = SL - 2 TL(f, d) + TS - NL + DI - DT (dB); the echo is detected when EM >= 0."""
    tl = transmission_loss_db(range_m, f_khz)
    budget = _echo_budget_db(source_level_db, target_strength_db, noise_db, directivity_db,
                             threshold_db)
    return budget - 2.0 * tl


def link_snr_db(
    range_m: Tensor, *, f_khz: float, source_level_db: float, noise_db: float, directivity_db: float
) -> Tensor:
    """Eq 12: a_ij = SL - TL - NL + DI (dB), the one-way SNR of the AUV i <-> j link."""
    return (source_level_db - noise_db + directivity_db) - transmission_loss_db(range_m, f_khz)


def range_for_loss_m(tl_db: float, f_khz: float) -> float:
    """Invert eq 7: the range (m) at which TL = tl_db (bisection; TL is increasing in d >= 1 m)."""
    lo, hi = 1.0, 1.0e6
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        tl = float(transmission_loss_db(torch.tensor(mid, dtype=torch.float64), f_khz))
        lo, hi = (mid, hi) if tl < tl_db else (lo, mid)
    return math.sqrt(lo * hi)


def detection_range_m(
    *,
    f_khz: float,
    source_level_db: float,
    target_strength_db: float,
    noise_db: float,
    directivity_db: float,
    threshold_db: float,
) -> float:
    """Range (m) where the echo margin of eq 6 is 0."""
    two_tl = _echo_budget_db(source_level_db, target_strength_db, noise_db, directivity_db,
                             threshold_db)
    return range_for_loss_m(two_tl / 2.0, f_khz)


def link_range_m(
    *,
    f_khz: float,
    source_level_db: float,
    noise_db: float,
    directivity_db: float,
    threshold_db: float,
) -> float:
    """Range (m) where the link SNR of eq 12 falls to DT."""
    return range_for_loss_m(source_level_db - noise_db + directivity_db - threshold_db, f_khz)
