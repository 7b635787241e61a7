"""Summary statistics shared by the RL and localization reports."""

from __future__ import annotations

import math

import numpy as np
from scipy import stats


def mean_ci(x: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Mean and 95 % CI half-width (Student t) along ``axis``; half-width 0 for one sample."""
    x = np.asarray(x, dtype=float)
    n = x.shape[axis]
    m = np.nanmean(x, axis=axis)
    if n < 2:
        return m, np.zeros_like(m)
    half = stats.t.ppf(0.975, n - 1) * np.nanstd(x, axis=axis, ddof=1) / math.sqrt(n)
    return m, half


def diff_ci(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    """Difference of means ``mean(a) - mean(b)`` and its 95 % CI half-width (Welch's t, the
    Welch-Satterthwaite degrees of freedom: the two samples may differ in size and variance).
    Each sample needs at least two values; half-width 0 when both have no spread."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.size < 2 or b.size < 2:
        raise ValueError(f"a difference CI needs >= 2 values per sample, got {a.size} and {b.size}")
    if np.ptp(a) == 0 and np.ptp(b) == 0:  # e.g. deterministic scenarios: exactly 0
        return float(a.mean() - b.mean()), 0.0
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    se2 = va + vb
    dof = se2**2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    return float(a.mean() - b.mean()), float(stats.t.ppf(0.975, dof) * math.sqrt(se2))
